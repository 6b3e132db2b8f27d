"""FMU export: every kind validates in FMPy for FMI 3.0 and 2.0 and runs the same Rust code as
the simulator (to the bit); a C program without Python loads the binary; saved states replay;
bad use is an FMI error with a logged message."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu  # noqa: E402

from embcore import Friction, Params, Plant, Stiffness, motor_angle, simulate_open_loop  # noqa: E402
from embcore.sim import simulate_closed_loop  # noqa: E402
from embcore.control import CascadedPi, ExplicitMpc, Nmpc, Ntoc, Step  # noqa: E402
from embcore.control.mpc import Axis, TableLayout, build_table  # noqa: E402
from embcore.control.tuning import tune_baseline_pi  # noqa: E402
from embcore.errors import InputError  # noqa: E402
from embcore.fmu import KINDS, build_compensator, export_fmu, simulate_fmu  # noqa: E402

P = Params.optimised()
TWO_PI = 2.0 * np.pi


def close(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-12) -> bool:
    """Equal to `rtol` relative to the column's largest magnitude."""
    scale = max(float(np.max(np.abs(expected))), 1e-300)
    return bool(np.max(np.abs(np.asarray(actual) - expected)) <= rtol * scale)


def proportional_law(q: np.ndarray) -> np.ndarray:
    """A saturated proportional ΔTm law (the explicit MPC's table needs some law; this is fast)."""
    target = np.clip(5e-4 * (q[:, 0] - q[:, 1]) + P.N * q[:, 1] - 0.015 * q[:, 2], -3.0, 3.0)
    return np.asarray(np.clip(target - q[:, 3], -3.0, 3.0), dtype=np.float64)


@pytest.fixture(scope="module")
def table(tmp_path_factory: pytest.TempPathFactory) -> Path:
    layout = TableLayout("thesis", [Axis([0.0, 1e3, 4e3, 12e3, 30e3]), Axis.uniform(0.0, 33e3, 12), Axis.dense_near_zero(-330.0, 330.0, 9, 15.0), Axis.uniform(-3.0, 3.0, 7)])
    return build_table(layout, proportional_law, progress=False, settings={"ts": 4e-3, "law": "proportional"}).save(tmp_path_factory.mktemp("table") / "p.embt")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory, table: Path) -> dict[tuple[str, int], Path]:
    folder = tmp_path_factory.mktemp("fmu")
    return {(kind, v): export_fmu(folder / f"{kind}{v}.fmu", kind, fmi_version=v, table=table) for kind in KINDS if kind != "controller" for v in (3, 2)}


@pytest.mark.parametrize("version", [3, 2])
@pytest.mark.parametrize("kind", ["plant", "closed-loop", "ntoc", "pi", "nmpc", "explicit-mpc", "lpv", "afc"])
def test_fmpy_validates_every_kind(fmus: dict[tuple[str, int], Path], kind: str, version: int) -> None:
    path = fmus[(kind, version)]
    assert validate_fmu(str(path)) == []
    description = fmpy.read_model_description(str(path))
    assert description.fmiVersion == f"{version}.0"
    assert description.coSimulation.canGetAndSetFMUstate and description.coSimulation.canSerializeFMUstate
    names = {v.name for v in description.modelVariables}
    if kind in ("plant", "closed-loop"):
        assert {"J", "Kt", "k1", "k2", "Fcl_max", "vq_max", "initial_motor_angle"} <= names
    else:
        assert "J" not in names and ("clamp_force_reference" if kind in ("lpv", "afc") else "torque_reference") in names
    with zipfile.ZipFile(path) as z:
        assert "resources/embcore.config" in z.namelist()


def torque_profile(n: int) -> np.ndarray:
    rng = np.random.default_rng(7)
    return np.repeat(rng.uniform(-0.6, 1.6, n // 20), 20)


@pytest.mark.parametrize("version", [3, 2])
def test_the_plant_fmu_matches_simulate_open_loop(fmus: dict[tuple[str, int], Path], version: int) -> None:
    torque = torque_profile(600)
    reference = simulate_open_loop(P, torque, 1e-3)
    times = np.arange(torque.size) * 1e-3
    result = simulate_fmu(fmus[("plant", version)], 0.6, step_size=1e-3, inputs={"torque_reference": (times, torque)})
    assert result.height == torque.size + 1
    for name, column in (("clamp_force", "clamp_force"), ("motor_angle", "motor_angle"), ("motor_speed", "motor_speed"), ("motor_current", "current")):
        assert close(result[name].to_numpy(), getattr(reference, column)), name
    # FMPy reads the outputs at t_k+1 before setting u_k+1: the voltage is the PI's answer to u_k.
    plant, voltage = Plant(P), [Plant(P).sample(torque[0])["voltage"]]
    for u in torque:
        plant.advance(u, 1e-3)
        voltage.append(plant.sample(u)["voltage"])
    assert close(result["voltage"].to_numpy(), np.array(voltage))


@pytest.mark.parametrize("version", [3, 2])
def test_parameters_set_in_the_fmu_are_the_model_s(tmp_path: Path, version: int) -> None:
    # Table 4.3 exported, Table 3.1's stiffness, inertia and friction set as start values.
    nominal = Params.nominal()
    path = export_fmu(tmp_path / "p.fmu", "plant", fmi_version=version)
    k1, k2 = nominal.k1, nominal.k2
    start = {"k1": k1, "k2": k2, "J": nominal.J, "TC": nominal.TC, "Ts0": nominal.Ts0, "Tv": nominal.Tv, "mu_s": nominal.mu_s, "omega_s": nominal.omega_s}
    torque = torque_profile(300)
    times = np.arange(torque.size) * 1e-3
    result = simulate_fmu(path, 0.3, step_size=1e-3, inputs={"torque_reference": (times, torque)}, start_values=start)
    expected = simulate_open_loop(nominal, torque, 1e-3)
    assert close(result["clamp_force"].to_numpy(), expected.clamp_force)
    assert not close(result["clamp_force"].to_numpy(), simulate_open_loop(P, torque, 1e-3).clamp_force, 1e-3)


def test_lugre_and_polynomial_callipers_export_their_coefficients(tmp_path: Path) -> None:
    lugre = P.replace(friction=Friction.lugre(sigma0=2e3, sigma1=0.5), stiffness=Stiffness.polynomial([10.0, 30.0, -0.2]))
    path = export_fmu(tmp_path / "l.fmu", "plant", params=lugre)
    assert validate_fmu(str(path)) == []
    names = {v.name for v in fmpy.read_model_description(str(path)).modelVariables}
    assert {"sigma0", "sigma1", "c1", "c2", "c3"} <= names and "k1" not in names
    torque = torque_profile(200)
    times = np.arange(torque.size) * 1e-3
    stiffer = lugre.replace(friction=Friction.lugre(sigma0=4e3, sigma1=0.5), stiffness=Stiffness.polynomial([10.0, 33.0, -0.2]))
    result = simulate_fmu(path, 0.2, step_size=1e-3, inputs={"torque_reference": (times, torque)}, start_values={"sigma0": 4e3, "c2": 33.0})
    assert close(result["clamp_force"].to_numpy(), simulate_open_loop(stiffer, torque, 1e-3).clamp_force)


@pytest.mark.parametrize("version", [3, 2])
def test_a_voltage_driven_plant_fmu_follows_the_armature_while_stuck(tmp_path: Path, version: int) -> None:
    # Held at 5 kN the motor sticks; a voltage Rm·5 A moves iq to 5 A along its time constant.
    path = export_fmu(tmp_path / "v.fmu", "plant", input="voltage", fmi_version=version)
    assert validate_fmu(str(path)) == []
    theta, iq0 = float(np.asarray(motor_angle(P, np.array([5e3])))[0]), P.N * 5e3 / P.Kt
    start = {"initial_motor_angle": theta, "initial_motor_current": iq0}
    result = simulate_fmu(path, 0.02, step_size=1e-3, inputs={"voltage_command": P.Rm * 5.0}, start_values=start)
    t = result["time"].to_numpy()
    exact = 5.0 + (iq0 - 5.0) * np.exp(-t * P.Rm / P.Lm)
    assert close(result["motor_current"].to_numpy(), exact, 1e-9)
    assert close(result["clamp_force"].to_numpy(), np.full(t.size, 5e3), 1e-9)
    assert np.all(result["voltage"].to_numpy() == P.Rm * 5.0)


@pytest.mark.parametrize("version", [3, 2])
def test_the_closed_loop_fmu_matches_simulate_closed_loop(fmus: dict[tuple[str, int], Path], version: int) -> None:
    reference = simulate_closed_loop(P, Ntoc(P), Step(20e3), 0.3)
    result = simulate_fmu(fmus[("closed-loop", version)], 0.3, step_size=1e-3, inputs={"clamp_force_reference": 20e3})
    for name in ("clamp_force", "motor_angle", "motor_speed", "torque_reference", "voltage"):
        assert close(result[name].to_numpy(), getattr(reference, name)), name
    assert abs(result["clamp_force"][-1] - 20e3) < 0.02 * 20e3


def test_a_reference_changed_between_samples_is_seen_at_the_next_sample(fmus: dict[tuple[str, int], Path]) -> None:
    # 200 µs communication steps under a 1 kHz controller: a step of the reference at 20.4 ms
    # takes effect at the 21 ms sample, as in simulate_closed_loop's reference sampled at 1 kHz.
    reference = simulate_closed_loop(P, Ntoc(P), Step(12e3, initial=3e3, at=0.0204), 0.06, record_rate=5000.0)
    times = np.array([0.0, 0.0204])
    result = simulate_fmu(fmus[("closed-loop", 3)], 0.06, step_size=2e-4, inputs={"clamp_force_reference": (times, np.array([3e3, 12e3]))})
    assert result.height == reference.clamp_force.size
    assert close(result["clamp_force"].to_numpy(), reference.clamp_force)


@pytest.mark.parametrize("controller", ["nmpc", "explicit-mpc"])
def test_closed_loop_fmus_with_the_mpcs_match_simulate_closed_loop(tmp_path: Path, table: Path, controller: str) -> None:
    law = Nmpc(P) if controller == "nmpc" else ExplicitMpc(table, params=P)
    reference = simulate_closed_loop(P, law, Step(13e3), 0.2, control_rate=250.0, record_rate=1000.0)
    path = export_fmu(tmp_path / "mpc.fmu", "closed-loop", controller=law)
    assert fmpy.read_model_description(str(path)).coSimulation is not None
    result = simulate_fmu(path, 0.2, step_size=1e-3, inputs={"clamp_force_reference": 13e3})
    for name in ("clamp_force", "motor_speed"):
        assert close(result[name].to_numpy(), getattr(reference, name)), name
    # The run's last row holds the command from before its end; the FMU samples at t = 0.2 s too.
    assert close(result["torque_reference"].to_numpy()[:-1], reference.torque_reference[:-1])
    assert abs(result["clamp_force"][-1] - 13e3) < 0.03 * 13e3


class Slave:
    """An FMPy instance of an FMU of either standard, with its log kept."""

    def __init__(self, path: Path) -> None:
        self.description = fmpy.read_model_description(str(path))
        self.version = int(self.description.fmiVersion[0])
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.log: list[str] = []
        unzipped = fmpy.extract(str(path))
        self.unzipped = unzipped
        kwargs = {"guid": self.description.guid, "unzipDirectory": unzipped, "modelIdentifier": self.description.coSimulation.modelIdentifier, "instanceName": "test"}
        if self.version == 3:
            self.fmu: Any = FMU3Slave(**kwargs)
            self.fmu.instantiate(logMessage=lambda env, status, category, message: self.log.append(message.decode()))
        else:
            self.fmu = FMU2Slave(**kwargs)
            self._logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, message: self.log.append(message.decode()))
            callbacks = fmi2CallbackFunctions(logger=self._logger, allocateMemory=fmi2CallbackAllocateMemoryTYPE(0), freeMemory=fmi2CallbackFreeMemoryTYPE(0))
            self.fmu.instantiate(callbacks=callbacks)
        self.time = 0.0

    def start(self, **parameters: float) -> None:
        self.set(**parameters)
        if self.version == 2:
            self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, **values: float) -> None:
        if values:
            setter = self.fmu.setFloat64 if self.version == 3 else self.fmu.setReal
            setter([self.vr[n] for n in values], list(values.values()))

    def get(self, *names: str) -> list[float]:
        getter = self.fmu.getFloat64 if self.version == 3 else self.fmu.getReal
        return list(getter([self.vr[n] for n in names]))

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def close(self) -> None:
        self.fmu.terminate()
        self.free()

    def free(self) -> None:
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)


@pytest.mark.parametrize("controller", ["ntoc", "pi"])
def test_a_controller_fmu_in_a_python_loop_reproduces_simulate_closed_loop(fmus: dict[tuple[str, int], Path], controller: str) -> None:
    law = Ntoc(P) if controller == "ntoc" else CascadedPi(tune_baseline_pi(P))
    reference = simulate_closed_loop(P, law, Step(13e3), 0.25)
    s = Slave(fmus[(controller, 3)])
    s.start()
    plant, force = Plant(P), []
    for _ in range(250):
        sample = plant.sample()
        force.append(sample["clamp_force"])
        s.set(clamp_force=sample["clamp_force"], motor_angle=sample["motor_angle"], motor_speed=sample["motor_speed"], clamp_force_reference=13e3)
        (command,) = s.get("torque_reference")
        s.step(1e-3)
        plant.advance(command, 1e-3)
    s.close()
    assert close(np.array(force), reference.clamp_force[:250])


@pytest.mark.parametrize("kind", ["lpv", "afc"])
def test_a_compensator_fmu_steps_as_the_compensator(fmus: dict[tuple[str, int], Path], kind: str) -> None:
    compensator = build_compensator(kind, P)
    s = Slave(fmus[(kind, 3)])
    s.start()
    ts = compensator.sample_time
    rng = np.random.default_rng(3)
    expected, got = [], []
    for k in range(400):
        angle, speed = TWO_PI * 5.0 * k * ts, TWO_PI * 5.0
        torque = 100.0 + 8.0 * np.sin(angle) + rng.normal(0.0, 0.5)
        if kind == "lpv":
            expected.append(compensator.step(torque, 100.0, speed))
        else:
            expected.append(compensator.step(torque, 100.0, angle, speed))
        s.set(measured_brake_torque=torque, brake_torque_reference=100.0, disc_angle=angle, wheel_speed=speed)
        got += s.get("clamp_force_reference")
        s.step(ts)
    s.close()
    assert got == expected
    assert np.ptp(got[200:]) > 10.0, "the compensator does not act"


@pytest.mark.parametrize("version", [3, 2])
def test_a_restored_state_replays_identically(fmus: dict[tuple[str, int], Path], version: int) -> None:
    s = Slave(fmus[("closed-loop", version)])
    s.start()

    def run(steps: int) -> list[float]:
        out = []
        for k in range(steps):
            s.set(clamp_force_reference=18e3 if k < 200 else 4e3)
            s.step(1e-3)
            out += s.get("clamp_force", "torque_reference", "motor_current")
        return out

    run(500)
    saved, at = s.fmu.getFMUState() if version == 3 else s.fmu.getFMUstate(), s.time
    serialised = s.fmu.serializeFMUState(saved) if version == 3 else s.fmu.serializeFMUstate(saved)
    first = run(500)
    for restore in (saved, s.fmu.deserializeFMUState(serialised) if version == 3 else s.fmu.deSerializeFMUstate(serialised)):
        (s.fmu.setFMUState if version == 3 else s.fmu.setFMUstate)(restore)
        s.time = at
        assert run(500) == first
    s.close()


def failing(s: Slave, call: Any, *args: Any, **kwargs: Any) -> str:
    """The message logged by a call that must fail with an FMI error."""
    before = len(s.log)
    with pytest.raises(FMICallException):
        call(*args, **kwargs)
    assert len(s.log) > before, "the error was not logged"
    return s.log[-1]


@pytest.mark.parametrize("version", [3, 2])
def test_bad_use_is_an_fmi_error_with_a_logged_message(fmus: dict[tuple[str, int], Path], version: int) -> None:
    s = Slave(fmus[("plant", version)])
    assert "Instantiated" in failing(s, s.step, 1e-3)
    s.set(J=-1.0)
    if version == 2:
        s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    assert "`J`" in failing(s, s.fmu.exitInitializationMode)
    s.set(J=P.J)
    s.fmu.exitInitializationMode()
    assert "fixed" in failing(s, s.set, Kt=0.1)
    assert "whole multiple" in failing(s, s.step, 3e-4)
    assert "must be finite" in failing(s, s.set, torque_reference=float("nan"))
    assert "output" in failing(s, s.set, clamp_force=1.0)
    s.step(2e-4)
    s.close()
    closed = Slave(fmus[("closed-loop", version)])
    closed.start()
    assert "Fcl_max" in failing(closed, closed.set, clamp_force_reference=40e3)
    closed.close()


def test_a_state_that_leaves_the_envelope_fails_the_step_and_says_so(fmus: dict[tuple[str, int], Path]) -> None:
    s = Slave(fmus[("plant", 3)])
    s.start()
    s.set(torque_reference=3.0)
    message = ""
    for _ in range(2000):
        try:
            s.step(1e-3)
        except FMICallException:
            message = s.log[-1]
            break
    assert "finite" in message or "integration" in message.lower(), message
    assert "Failed" in failing(s, s.step, 1e-3)
    s.free()


def test_a_c_program_without_python_runs_the_plant_fmu(fmus: dict[tuple[str, int], Path], tmp_path: Path) -> None:
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler on this machine")
    headers = Path(fmpy.__file__).parent / "c-code"
    harness = tmp_path / "harness"
    subprocess.run([compiler, "-std=c99", "-Wall", "-Werror", f"-I{headers}", str(Path(__file__).parent / "fmu" / "harness.c"), "-o", str(harness), "-ldl"], check=True)
    path = fmus[("plant", 3)]
    folder = tmp_path / "unzipped"
    zipfile.ZipFile(path).extractall(folder)
    description = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    library = folder / "binaries" / "x86_64-linux" / "embcore_plant.so"
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin")}
    run = subprocess.run(
        [str(harness), str(library), f"{folder / 'resources'}{os.sep}", description.guid, str(vr["torque_reference"]), str(vr["clamp_force"])],
        capture_output=True, text=True, env=env, check=True,
    )
    lines = dict(line.split(" ", 1) for line in run.stdout.splitlines())
    nm = shutil.which("nm")
    if nm:  # nothing of Python's is needed: no libpython, no Py* symbol left to resolve
        undefined = subprocess.run([nm, "-D", "--undefined-only", str(library)], capture_output=True, text=True, check=True).stdout
        assert not [s for s in undefined.split() if s.startswith(("Py", "_Py"))]
    readelf = shutil.which("readelf")
    if readelf:
        assert "libpython" not in subprocess.run([readelf, "-d", str(library)], capture_output=True, text=True, check=True).stdout
    torque = np.where(np.arange(1000) < 500, 0.8, 0.3)
    expected = simulate_open_loop(P, torque, 1e-3).clamp_force[-1]
    assert lines["loaded"] == "RTLD_NOW"
    assert lines["version"] == "3.0"
    assert abs(float(lines["clamp_force"]) - expected) <= 1e-12 * expected
    assert float(lines["time"]) == pytest.approx(1.0, abs=1e-12)
    assert lines["errors"] == "3 of 3, logged 4"  # and the step before initialisation
    assert "not a whole multiple" in run.stderr


def test_export_refuses_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="kind"):
        export_fmu(tmp_path / "x.fmu", "observer")
    with pytest.raises(InputError, match="fmi_version"):
        export_fmu(tmp_path / "x.fmu", fmi_version=1)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="step_size"):
        export_fmu(tmp_path / "x.fmu", step_size=3e-4)
    with pytest.raises(InputError, match="controller"):
        export_fmu(tmp_path / "x.fmu", "plant", controller=Ntoc(P))
    with pytest.raises(InputError, match="control_period"):
        export_fmu(tmp_path / "x.fmu", "closed-loop", control_rate=3000.0)
    with pytest.raises(InputError, match="own sample time"):
        export_fmu(tmp_path / "x.fmu", "nmpc", control_rate=1000.0)
    with pytest.raises(InputError, match="input"):
        export_fmu(tmp_path / "x.fmu", "closed-loop", input="voltage")
    assert not (tmp_path / "x.fmu").exists()


def test_simulate_fmu_refuses_times_off_the_fmu_grid(fmus: dict[tuple[str, int], Path]) -> None:
    with pytest.raises(InputError, match="step"):
        simulate_fmu(fmus[("plant", 3)], 0.01, step_size=3e-4)
    with pytest.raises(InputError, match="torque_reference"):
        simulate_fmu(fmus[("plant", 2)], 0.01, inputs={"torque_reference": ([0.0, 0.0051], [1.0, 0.0])})


def test_the_same_export_gives_the_same_token(tmp_path: Path) -> None:
    a = fmpy.read_model_description(str(export_fmu(tmp_path / "a.fmu", "closed-loop")))
    b = fmpy.read_model_description(str(export_fmu(tmp_path / "b.fmu", "closed-loop")))
    c = fmpy.read_model_description(str(export_fmu(tmp_path / "c.fmu", "closed-loop", params=Params.nominal())))
    assert a.guid == b.guid != c.guid


def test_cli_exports_an_fmu(tmp_path: Path) -> None:
    out = tmp_path / "cl.fmu"
    subprocess.run([sys.executable, "-m", "embcore", "export", "fmu", "closed-loop", "-o", str(out), "--fmi", "2", "--controller", "pi", "--params", "nominal"], check=True, capture_output=True)
    assert validate_fmu(str(out)) == []
    description = fmpy.read_model_description(str(out))
    assert description.fmiVersion == "2.0"
    start = {v.name: float(v.start) for v in description.modelVariables if v.start is not None}
    assert start["Tv"] == Params.nominal().Tv


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.integers(1, 25), st.booleans(), st.floats(-3.5, 3.5)), min_size=1, max_size=12))
def test_any_sequence_of_steps_is_run_or_refused_by_the_rule(fmus: dict[tuple[str, int], Path], steps: list[tuple[int, bool, float]]) -> None:
    # A communication step of n·200 µs runs; one off the grid is refused and changes nothing.
    s = Slave(fmus[("plant", 3)])
    s.start()
    for n, off_grid, torque in steps:
        s.set(torque_reference=torque)
        h = n * 2e-4 + (7e-5 if off_grid else 0.0)
        before = s.get("clamp_force", "motor_speed")
        if off_grid:
            assert "whole multiple" in failing(s, s.step, h)
            assert s.get("clamp_force", "motor_speed") == before
        else:
            s.step(h)
        (now,) = s.fmu.getFloat64([0])
        assert now == pytest.approx(s.time, abs=1e-12)
        current, voltage = s.get("motor_current", "voltage")
        i_max = P.i_max if P.i_max is not None else P.Tm_max / P.Kt
        assert abs(current) <= i_max * (1 + 1e-12) and abs(voltage) <= P.vq_max * (1 + 1e-12)
    s.close()


def test_the_benchmark_runs_and_agrees(tmp_path: Path) -> None:
    # The smoke version of benchmarks/fmu_plant.py (the long one: benchmarks/README.md).
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "fmu_plant.py"
    run = subprocess.run([sys.executable, str(script), "--seconds", "1", "--fmpy-seconds", "0.5", "--repeats", "1"], capture_output=True, text=True, check=True)
    result = json.loads(run.stdout.strip().splitlines()[-1])
    # The script itself checks that every run ends on simulate_open_loop's clamp force.
    assert result["simulated_s"] == 1.0 and result["fmu_fmpy_loop_s"] > 0.0 and result["fmu_simulate_fmu_s"] > 0.0
