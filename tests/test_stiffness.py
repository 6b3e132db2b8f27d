"""Any calliper's stiffness: the cubic (3.8), a polynomial and a press-measured table (PCHIP).

References are independent of the core: ``scipy.interpolate.PchipInterpolator`` for the table,
numpy for the polynomial, and scipy ``solve_ivp(method="Radau")`` on the model equations written
here (the control-oriented model) or in ``embcore.validation`` (the full-order model).
"""

from __future__ import annotations

import sys
from pathlib import Path

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import given, settings
from scipy.integrate import solve_ivp
from scipy.interpolate import PchipInterpolator

from embcore import Friction, Params, Stiffness, simulate_open_loop
from embcore.errors import OutOfRangeError, ParameterError
from embcore.scenario import Scenario, ScenarioError, load_scenario
from embcore.validation import ReferenceCurve, simulate_full_order_scipy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from profiles import clamp_release_cycle  # noqa: E402

P = Params.optimised()


def press_curve(points: int = 16, stiffer: float = 1.3) -> Stiffness:
    """A measured-looking curve: Table 4.3's cubic with the angle shrunk so that it is
    ``stiffer`` times as stiff (dF/dθ) at 20 kN, sampled at ``points`` angles to 45 kN."""
    theta_20 = float(P.motor_angle(20e3))
    scale = stiffer  # F(θ·s) has s times the slope at the same force
    angles = np.linspace(0.0, float(P.stiffness_curve.angle(45e3)) / scale, points)
    forces = P.clamp_force(angles * scale)
    curve = Stiffness.table(angles, forces)
    assert abs(float(curve.slope(theta_20 / scale)) / float(P.stiffness_curve.slope(theta_20)) - stiffer) < 0.02
    return curve


CURVES = {
    "cubic": P.stiffness_curve,
    "quartic": Stiffness.polynomial([150.0, 25.0, 0.2, -0.003]),
    "table": press_curve(),
}


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.floats(0.05, 5.0), min_size=1, max_size=30),
    rises=st.lists(st.floats(1.0, 4000.0), min_size=30, max_size=30),
)
def test_the_table_is_scipys_pchip_extended_by_its_end_line(steps: list[float], rises: list[float]) -> None:
    angle = np.concatenate([[0.0], np.cumsum(steps)])
    force = np.concatenate([[0.0], np.cumsum(rises[: len(steps)])])
    curve = Stiffness.table(angle, force)
    reference = PchipInterpolator(angle, force)
    inside = np.linspace(0.0, angle[-1], 257)
    scale = force[-1]
    np.testing.assert_allclose(curve.force(inside), reference(inside), rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(curve.slope(inside[1:-1]), reference.derivative()(inside[1:-1]), rtol=1e-8, atol=1e-10 * scale)
    end_slope = float(reference.derivative()(angle[-1]))
    beyond = angle[-1] + np.array([0.5, 3.0])
    np.testing.assert_allclose(curve.force(beyond), force[-1] + end_slope * (beyond - angle[-1]), rtol=1e-12)
    assert np.all(curve.force([-1.0, -1e-9, 0.0]) == 0.0)
    back = curve.angle(np.linspace(0.0, force[-1], 33))
    np.testing.assert_allclose(curve.force(back), np.linspace(0.0, force[-1], 33), rtol=1e-9, atol=1e-9 * scale)


def test_the_polynomial_is_numpys() -> None:
    c = [150.0, 25.0, 0.2, -0.003]
    curve = Stiffness.polynomial(c)
    poly = np.polynomial.Polynomial([0.0, *c])
    theta = np.linspace(0.01, 60.0, 50)
    np.testing.assert_allclose(curve.force(theta), poly(theta), rtol=1e-13)
    np.testing.assert_allclose(curve.slope(theta), poly.deriv()(theta), rtol=1e-12)
    np.testing.assert_allclose(curve.curvature(theta), poly.deriv(2)(theta), rtol=1e-11, atol=1e-9)
    assert curve.force(-2.0) == 0.0
    # The cubic as a polynomial is the cubic.
    k1, k2 = P.k1, P.k2
    np.testing.assert_allclose(Stiffness.polynomial([0.0, k2, k1]).force(theta), P.clamp_force(theta), rtol=1e-13)


@pytest.mark.parametrize("name", CURVES)
def test_every_kind_inverts_and_has_a_consistent_slope(name: str) -> None:
    curve = CURVES[name]
    params = P.replace(stiffness=curve)
    forces = np.linspace(0.0, P.Fcl_max, 41)
    theta = params.motor_angle(forces)
    np.testing.assert_allclose(params.clamp_force(theta), forces, rtol=1e-10, atol=1e-8)
    h = 1e-6
    t = np.linspace(0.5, float(theta[-1]), 20)
    fd = (curve.force(t + h) - curve.force(t - h)) / (2 * h)
    np.testing.assert_allclose(curve.slope(t), fd, rtol=1e-6)
    with pytest.raises(OutOfRangeError, match="clamp_force"):
        params.motor_angle(P.Fcl_max * 1.01)
    assert np.all(np.diff(params.clamp_force(np.linspace(0, float(theta[-1]), 500))) > 0)


def test_bad_curves_are_refused_naming_the_offending_point() -> None:
    with pytest.raises(ParameterError, match=r"motor_angle.*point 2"):
        Stiffness.table([0.0, 1.0, 1.0], [0.0, 10.0, 20.0])
    with pytest.raises(ParameterError, match=r"clamp_force.*point 2"):
        Stiffness.table([0.0, 1.0, 2.0], [0.0, 10.0, 5.0])
    with pytest.raises(ParameterError, match=r"point 1"):
        Stiffness.table([0.0, 1.0, 2.0], [0.0, float("nan"), 5.0])
    with pytest.raises(ParameterError, match="contact"):
        Stiffness.table([0.5, 1.0], [0.0, 10.0])
    with pytest.raises(ParameterError, match="2..=64"):
        Stiffness.table(np.arange(70.0), np.arange(70.0))
    with pytest.raises(ParameterError, match="rises from"):
        Stiffness.polynomial([-1.0, 0.0, 1.0])
    with pytest.raises(ParameterError, match="leading"):
        Stiffness.polynomial([1.0, 0.0])
    with pytest.raises(ParameterError, match="1-D"):
        Stiffness.polynomial([[1.0]])
    # A curve that flattens out before the force limit cannot drive a brake to it.
    flat = Stiffness.table([0.0, 10.0, 20.0, 30.0], [0.0, 5e3, 8e3, 8.01e3])
    assert flat.peak_force < P.Fcl_max
    with pytest.raises(ParameterError, match="Fcl_max"):
        P.replace(stiffness=flat)
    falling = Stiffness.polynomial([100.0, -1.0])
    with pytest.raises(ParameterError, match="peaks at"):
        P.replace(stiffness=falling)


def test_params_carry_the_stiffness(tmp_path: Path) -> None:
    table = CURVES["table"]
    params = P.replace(stiffness=table)
    assert params.stiffness == table and params.stiffness_curve == table
    assert params.to_dict()["stiffness"] == table.to_dict()
    assert "stiffness" not in P.to_dict()
    # The cubic is k1, k2: replace(stiffness=cubic) sets them and keeps the default form.
    cubic = P.replace(stiffness=Stiffness.cubic(-0.2, 30.0))
    assert (cubic.k1, cubic.k2, cubic.stiffness) == (-0.2, 30.0, None)
    assert params.replace(stiffness=Stiffness.cubic(P.k1, P.k2)) == P
    with pytest.raises(ParameterError, match="no effect"):
        params.replace(k1=-0.1)
    with pytest.raises(ParameterError, match="not both"):
        P.replace(k1=-0.1, stiffness=Stiffness.cubic(-0.2, 30.0))
    with pytest.raises(ParameterError, match="embcore.Stiffness"):
        P.replace(stiffness="table")  # type: ignore[arg-type]
    # Hashes: the default's is unchanged by the new field, another curve's differs.
    from embcore.control.mpc import parameter_hash

    assert parameter_hash(P) != parameter_hash(params)
    assert parameter_hash(params) == parameter_hash(P.replace(stiffness=press_curve()))
    # A CSV press file.
    path = tmp_path / "press.csv"
    path.write_text("motor_angle,clamp_force\n" + "".join(f"{a!r},{f!r}\n" for a, f in zip(table.motor_angle, table.clamp_force)))
    assert Stiffness.from_csv(path) == table
    assert Stiffness.from_dict(table.to_dict()) == table


def _reduced_radau(params: Params, torque: np.ndarray, dt: float) -> np.ndarray:
    """The control-oriented model (3.22) with smooth friction (3.11)–(3.12), on its own."""
    force_of = ReferenceCurve(params).force
    p = params

    def rhs(_t: float, x: np.ndarray, tm: float) -> list[float]:
        force = force_of(x[0])
        static = p.Ts0 + p.mu_s * force
        level = p.TC + (static - p.TC) / (1.0 + (x[1] / p.omega_s) ** 2)
        friction = p.Tv * x[1] + level * np.tanh(p.eps * x[1])
        return [x[1], (-p.N * force - friction + tm) / p.J]

    x = np.zeros(2)
    forces = [0.0]
    for tm in torque:
        x = solve_ivp(rhs, (0.0, dt), x, method="Radau", rtol=1e-10, atol=1e-12, args=(float(tm),)).y[:, -1]
        forces.append(force_of(x[0]))
    return np.asarray(forces)


def _rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


@pytest.mark.parametrize("name", CURVES)
def test_the_control_oriented_model_matches_radau_for_every_kind(name: str) -> None:
    params = P.replace(stiffness=CURVES[name])
    torque = clamp_release_cycle(0.3)
    ours = simulate_open_loop(params, torque, 1e-3, model="reduced", substeps=4)
    reference = _reduced_radau(params, torque, 1e-3)
    span = np.ptp(reference)
    assert span > 5e3
    assert _rms(ours.clamp_force, reference) < 2e-3 * span, f"{_rms(ours.clamp_force, reference):.3g} N of {span:.0f} N"


@pytest.mark.parametrize("friction", ["karnopp", "smooth"])
@pytest.mark.parametrize("name", ["quartic", "table"])
def test_the_full_order_model_matches_radau_for_every_kind(name: str, friction: str) -> None:
    params = P.replace(stiffness=CURVES[name])
    torque = clamp_release_cycle(0.3)
    ours = simulate_open_loop(params, torque, 1e-3, friction=friction)  # type: ignore[arg-type]
    reference = simulate_full_order_scipy(params, torque, 1e-3, friction=friction, rtol=1e-10, atol=1e-12)  # type: ignore[arg-type]
    span = np.ptp(reference["clamp_force"])
    assert span > 5e3
    error = _rms(ours.clamp_force, reference["clamp_force"])
    assert error < 2e-3 * span, f"{error:.3g} N of {span:.0f} N"


@pytest.mark.parametrize("name", CURVES)
def test_the_discrete_model_is_the_euler_map_on_the_curve(name: str) -> None:
    params = P.replace(stiffness=CURVES[name])
    torque = clamp_release_cycle(0.1)
    ours = simulate_open_loop(params, torque, 1e-3, model="discrete", method="euler")
    force_of = ReferenceCurve(params).force
    p, dt = params, 1e-3
    theta, omega, forces = 0.0, 0.0, [0.0]
    for tm in torque:
        force = force_of(theta)
        level = p.TC + (p.Ts0 + p.mu_s * force - p.TC) / (1.0 + (omega / p.omega_s) ** 2)
        friction = p.Tv * omega + level * np.tanh(p.eps * omega)
        theta, omega = theta + dt * omega, omega + dt * (tm - p.N * force - friction) / p.J  # (3.25)
        forces.append(force_of(theta))
    np.testing.assert_allclose(ours.clamp_force, forces, rtol=1e-9, atol=1e-6)


def test_a_table_of_the_cubics_own_points_reproduces_the_cubic_model() -> None:
    angles = np.linspace(0.0, 70.0, 48)
    table = Stiffness.table(angles, P.clamp_force(angles))
    torque = clamp_release_cycle(0.6)
    cubic = simulate_open_loop(P, torque, 1e-3)
    tabulated = simulate_open_loop(P.replace(stiffness=table), torque, 1e-3)
    span = np.ptp(cubic.clamp_force)
    assert _rms(cubic.clamp_force, tabulated.clamp_force) < 1e-3 * span


def test_a_scenario_names_its_stiffness(tmp_path: Path) -> None:
    table = CURVES["table"]
    (tmp_path / "press.csv").write_text(
        "motor_angle,clamp_force\n" + "".join(f"{a!r},{f!r}\n" for a, f in zip(table.motor_angle, table.clamp_force))
    )
    text = '''name = "press"
duration = 0.2
[plant.stiffness]
kind = "table"
file = "press.csv"
[reference]
kind = "step"
target = 10000.0
'''
    (tmp_path / "press.toml").write_text(text)
    scenario = load_scenario(tmp_path / "press.toml")
    assert scenario.plant.params().stiffness == table
    poly = Scenario.from_toml(text.replace('kind = "table"\nfile = "press.csv"', 'kind = "polynomial"\ncoefficients = [150.0, 25.0, 0.2, -0.003]'))
    assert poly.plant.params().stiffness == CURVES["quartic"]
    for bad, match in (
        ('kind = "polynomial"', "needs it"),
        ('kind = "table"', "either `file`"),
        ('kind = "cubic"\nfile = "x.csv"', "not used"),
        ('kind = "table"\nfile = "missing.csv"', "plant.stiffness"),
    ):
        with pytest.raises(ScenarioError, match=match):
            Scenario.from_toml(text.replace('kind = "table"\nfile = "press.csv"', bad)).plant.params()


# LuGre friction -------------------------------------------------------------------------------

LUGRE = Friction.lugre(1e4, 0.3)


def _reduced_lugre_radau(params: Params, torque: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The control-oriented model with LuGre friction, x = [θ, ω, z], on its own."""
    force_of = ReferenceCurve(params).force
    p, s0, s1 = params, LUGRE.sigma0, LUGRE.sigma1
    assert s0 is not None and s1 is not None

    def rhs(_t: float, x: np.ndarray, tm: float) -> list[float]:
        force = force_of(x[0])
        g = p.TC + (p.Ts0 + p.mu_s * force - p.TC) * np.exp(-((x[1] / p.omega_s) ** 2))
        rate = x[1] - s0 * abs(x[1]) * x[2] / g
        friction = s0 * x[2] + s1 * rate + p.Tv * x[1]
        return [x[1], (tm - p.N * force - friction) / p.J, rate]

    x = np.zeros(3)
    forces, bristle = [0.0], [0.0]
    for tm in torque:
        x = solve_ivp(rhs, (0.0, dt), x, method="Radau", rtol=1e-10, atol=[1e-12, 1e-10, 1e-14], args=(float(tm),)).y[:, -1]
        forces.append(force_of(x[0]))
        bristle.append(x[2])
    return np.asarray(forces), np.asarray(bristle)


@pytest.mark.parametrize("name", ["cubic", "table"])
def test_lugre_control_oriented_model_matches_radau(name: str) -> None:
    params = P.replace(stiffness=CURVES[name], friction=LUGRE)
    torque = clamp_release_cycle(0.3)
    ours = simulate_open_loop(params, torque, 1e-3, model="reduced", substeps=4)
    forces, bristle = _reduced_lugre_radau(params, torque, 1e-3)
    span = np.ptp(forces)
    assert _rms(ours.clamp_force, forces) < 2e-3 * span
    assert ours.bristle is not None
    # z settles within microseconds while sliding: an L-stable step lands on its quasi-steady value,
    # and the largest gaps are at the reversals.
    assert np.max(np.abs(ours.bristle - bristle)) < 0.05 * np.max(np.abs(bristle))
    assert _rms(ours.bristle, bristle) < 0.01 * np.max(np.abs(bristle))


def test_lugre_full_order_model_matches_radau() -> None:
    params = P.replace(friction=LUGRE)
    torque = clamp_release_cycle(0.3)
    ours = simulate_open_loop(params, torque, 1e-3)
    reference = simulate_full_order_scipy(params, torque, 1e-3, rtol=1e-10, atol=1e-12)
    span = np.ptp(reference["clamp_force"])
    assert span > 5e3
    assert _rms(ours.clamp_force, reference["clamp_force"]) < 2e-3 * span
    assert ours.bristle is not None
    np.testing.assert_allclose(ours.bristle, reference["bristle"], rtol=0, atol=0.05 * np.max(np.abs(reference["bristle"])))
    assert np.max(np.abs(ours.current)) <= params.current_limit  # type: ignore[arg-type]
    assert np.max(np.abs(ours.voltage)) <= params.vq_max  # type: ignore[arg-type]


def test_lugre_parameters_and_their_errors() -> None:
    params = P.replace(friction=Friction.lugre(2e4, 0.5, sigma2=2e-3, TC=0.1))
    assert (params.Tv, params.TC) == (2e-3, 0.1)
    assert params.friction == Friction.lugre(2e4, 0.5)
    model = params.friction_model
    assert (model.sigma2, model.TC, model.Ts0) == (2e-3, 0.1, P.Ts0)
    assert params.to_dict()["friction"] == {"kind": "lugre", "sigma0": 2e4, "sigma1": 0.5}
    assert P.replace(friction=Friction.thesis()) == P
    from embcore.control.mpc import parameter_hash

    assert parameter_hash(params) != parameter_hash(P)
    with pytest.raises(ParameterError, match="sigma0"):
        Friction.lugre(0.0, 0.5)
    with pytest.raises(ParameterError, match="sigma1"):
        Friction.lugre(1e4, -1.0)
    with pytest.raises(ParameterError, match="TC"):
        P.replace(friction=LUGRE, TC=0.0)
    with pytest.raises(ParameterError, match="given twice"):
        P.replace(friction=Friction.lugre(1e4, 0.3, TC=0.1), TC=0.2)
    with pytest.raises(ParameterError, match="discrete model"):
        simulate_open_loop(P.replace(friction=LUGRE), np.zeros(5), 1e-3, model="discrete")
    from embcore.ident import run_ekf, simulate_identification_model
    from embcore.ident.ekf import gradient_order

    plant = P.replace(friction=LUGRE)
    run = simulate_identification_model(plant, np.full(5, 1.0))  # any structure: see test_ident_structures
    ekf = run_ekf(plant, np.full(5, 1.0), run.outputs / [1e-4, 1e-2], torque_noise_variance=1e-4, output_noise_std=(20.0, 1.0), gradient=True)
    assert ekf.gradient is not None and ekf.gradient.shape == (len(gradient_order(plant)),)
    assert np.all(np.isfinite(ekf.gradient)) and gradient_order(plant)[7:9] == ("sigma0", "sigma1")


def test_a_scenario_names_its_friction() -> None:
    text = 'name = "lugre"\nduration = 0.1\n[plant.friction]\nkind = "lugre"\nsigma0 = 10000.0\nsigma1 = 0.3\nTC = 0.12\n'
    params = Scenario.from_toml(text).plant.params()
    assert params.friction == LUGRE and params.TC == 0.12
    short = Scenario.from_toml('name = "s"\n[plant]\nfriction = "smooth"\n')
    assert short.plant.friction.simulated == "smooth" and short.plant.params().friction is None
    with pytest.raises(ScenarioError, match="needs sigma0"):
        Scenario.from_toml('name = "s"\n[plant.friction]\nkind = "lugre"\n')
    with pytest.raises(ScenarioError, match="only for kind"):
        Scenario.from_toml('name = "s"\n[plant.friction]\nkind = "karnopp"\nsigma0 = 1.0\n')
