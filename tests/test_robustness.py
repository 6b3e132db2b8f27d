"""Bad and extreme API arguments and scenario keys: a clear error naming the argument, before any
work, never an abort, a hang, a NaN result or a 'converged' non-solution (issue: "nothing hangs")."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import embcore
from embcore.control import MpcSettings, Ntoc, Step, nmpc_solve, simulate_closed_loop
from embcore.errors import InputError, OutOfRangeError
from embcore.scenario import Scenario, ScenarioError, load_scenario

P = embcore.Params.optimised()


def _interrupt_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.parametrize(("model", "integrator"), [("full", "auto"), ("reduced", "sdirk3")])
def test_a_huge_hold_stops_on_ctrl_c(model: str, integrator: str, default_sigint: None) -> None:
    # 3 samples of 1e9 s: minutes of work that ignored Ctrl-C; the core now polls every ~1 ms.
    timer = _interrupt_after(0.3)
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        embcore.simulate_open_loop(P, np.ones(3), 1e9, model=model, integrator=integrator)  # type: ignore[arg-type]
    timer.join()
    assert time.perf_counter() - start < 0.3 + 1.0


def test_the_layered_reduced_model_rests_through_a_huge_hold_in_long_steps() -> None:
    # With its default steps the control-oriented model crosses the air gap and clamps in 200 µs
    # RK4 steps, then rests in static friction, where the layer's controlled SDIRK3 steps grow to
    # the whole sample: 3 samples of 1e9 s take milliseconds and end at the torque balance
    # N·Fcl = Tm (the smooth friction's creep has run its course).
    start = time.perf_counter()
    result = embcore.simulate_open_loop(P, np.ones(3), 1e9, model="reduced")
    assert time.perf_counter() - start < 5.0
    assert np.all(np.isfinite(result.motor_angle)) and np.all(result.clamp_force >= 0.0)
    assert P.N * result.clamp_force[-1] == pytest.approx(1.0, rel=1e-6)
    assert abs(result.motor_speed[-1]) < 1e-9


def test_a_long_closed_loop_chunk_stops_on_ctrl_c(default_sigint: None, tmp_path: Path) -> None:
    log = tmp_path / "run.mcap"
    run = embcore.control.start_run(P, Ntoc(P), Step(20e3), log_path=str(log))
    run.advance(0.1)
    timer = _interrupt_after(0.3)
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        run.advance(3600.0)
    timer.join()
    assert time.perf_counter() - start < 0.3 + 1.0
    # Its state no longer matches its time: it refuses to go on, and its log keeps the whole chunks.
    with pytest.raises(embcore.errors.EmbcoreError, match="interrupted"):
        run.advance(0.1)
    run.finish()
    assert embcore.read_log(log).height == 100  # read while the run object is alive: flushed, no warning


def test_an_interrupted_plant_stays_where_it_was(default_sigint: None) -> None:
    plant = embcore.Plant(P)
    plant.advance(2.0, 0.01)
    before = plant.sample()
    timer = _interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        plant.advance(1.0, 1e9)
    timer.join()
    assert plant.sample() == before


def test_a_result_beyond_memory_is_an_error_not_an_abort() -> None:
    start = time.perf_counter()
    with pytest.raises(InputError, match=r"duration.*TB"):
        simulate_closed_loop(P, Ntoc(P), Step(20e3), 1e9)
    assert time.perf_counter() - start < 1.0


def test_an_open_loop_result_beyond_an_address_space_limit_is_an_error(tmp_path: Path) -> None:
    # Under `ulimit -v 4 GB`, 1e8 discrete samples (≈ 5 GB of columns) aborted the process.
    script = (
        "import resource, numpy as np, embcore\n"
        "from embcore.errors import InputError\n"
        "resource.setrlimit(resource.RLIMIT_AS, (4 << 30, resource.RLIM_INFINITY))\n"
        "torque = np.zeros(10**8)\n"
        "try:\n"
        "    embcore.simulate_open_loop(embcore.Params.optimised(), torque, 1e-3, model='discrete')\n"
        "except InputError as error:\n"
        "    print('InputError:', error)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "InputError" in done.stdout and "torque" in done.stdout


@pytest.mark.parametrize("model", ["full", "reduced", "discrete"])
@pytest.mark.parametrize("x0", [(1e6, 0.0), (0.0, 1e12), (1000.0, 0.0), (-1e4, 0.0), (0.0, -2e3)])
def test_initial_states_outside_the_envelope_are_refused(model: str, x0: tuple[float, float]) -> None:
    name = "motor_angle" if x0[0] != 0.0 else "motor_speed"
    with pytest.raises(OutOfRangeError, match=name):
        embcore.simulate_open_loop(P, np.ones(3), 1e-3, model=model, x0=x0)  # type: ignore[arg-type]


def test_states_inside_the_envelope_give_finite_results() -> None:
    top = float(P.motor_angle(P.Fcl_max))
    for x0 in [(top, 0.0), (-100.0, 0.0), (5.0, 0.99 * P.vq_max / P.Kb)]:
        r = embcore.simulate_open_loop(P, np.full(20, -3.0), 1e-3, x0=x0)
        assert all(np.all(np.isfinite(c)) for c in r.to_polars().to_numpy().T)
        assert np.all(r.clamp_force >= 0.0)


def test_an_unstable_explicit_step_is_an_error_not_nan() -> None:
    with pytest.raises(embcore.errors.IntegrationError, match="finite"):
        embcore.simulate_open_loop(P, np.full(50, 3.0), 1.0, model="discrete", x0=(5.0, 0.0))


def test_nmpc_refuses_states_outside_the_envelope() -> None:
    settings = MpcSettings(hp=10, hu=2)
    with pytest.raises(OutOfRangeError, match="motor_speed"):
        nmpc_solve(P, settings, 20e3, clamp_force=400.0, motor_speed=1e12, previous_torque=0.0)
    with pytest.raises(OutOfRangeError, match="previous_torque"):
        nmpc_solve(P, settings, 20e3, clamp_force=400.0, motor_speed=0.0, previous_torque=5.0)
    sol = nmpc_solve(P, settings, 20e3, clamp_force=400.0, motor_speed=0.99 * P.vq_max / P.Kb, previous_torque=0.0)
    assert np.isfinite(sol.cost) and sol.status in ("converged", "iteration_limit", "stalled")


def _scenario_file(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "s.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def test_scenario_keys_that_ended_in_a_traceback(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"reference\.at"):
        Scenario.from_dict({"duration": 0.1, "reference": {"kind": "step", "at": 0.5}})
    with pytest.raises(ScenarioError, match=r"sensors\.counts_per_revolution"):
        Scenario.from_dict({"sensors": {"counts_per_revolution": 1e308}})
    with pytest.raises(ScenarioError, match="UTF-8"):
        load_scenario(_scenario_file(tmp_path, b'name = "caf\xe9"\n'))
    (tmp_path / "ref.csv").write_text("force\n100\nlots\n300\n")
    scenario = load_scenario(_scenario_file(tmp_path, '[reference]\nkind = "file"\npath = "ref.csv"\ncolumn = "force"\n'))
    from embcore.run import reference_for

    with pytest.raises(ScenarioError, match=r"reference\.column"):
        reference_for(scenario)
    (tmp_path / "ref.csv").write_text("force\n100\n40000\n")
    with pytest.raises(ScenarioError, match=r"reference\.column.*row 1"):
        reference_for(scenario)


def test_the_encoder_limit_is_checked_by_the_core_too() -> None:
    from embcore.control import Sensors
    from embcore.errors import ParameterError

    with pytest.raises(ParameterError, match="counts_per_revolution"):
        simulate_closed_loop(P, Ntoc(P), Step(1e3), 0.01, sensors=Sensors(counts_per_revolution=1e308))
