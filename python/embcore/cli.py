"""The ``embcore`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from embcore import __git_hash__, __version__


def _demo(args: argparse.Namespace) -> int:
    from embcore.demo import clamp_hold_release

    result, summary = clamp_hold_release()
    print("embcore demo: open-loop clamp / hold / release on the full-order EMB model (Table 4.3)")
    for line in summary.lines():
        print("  " + line)
    if args.parquet is not None:
        args.parquet.parent.mkdir(parents=True, exist_ok=True)
        result.to_polars().write_parquet(args.parquet)
        print(f"  trajectory written to {args.parquet}")
    return 0


def _rerun_sink(spec: list[str] | None, name: str) -> object | None:
    from embcore.errors import InputError
    from embcore.io.rerun import RerunSink

    if not spec or spec[0] == "none":
        return None
    mode, target = spec[0], (spec[1] if len(spec) > 1 else None)
    if mode not in ("spawn", "save", "connect"):
        raise InputError(f"input `--rerun` = {mode!r}; allowed none, spawn, save PATH, connect URL")
    return RerunSink(mode, target, name=name)  # type: ignore[arg-type]


def _run_drive(args: argparse.Namespace) -> int:
    from embcore.drive import DRIVE_ENTITIES, drive_blueprint, load_drive_scenario, run_drive
    from embcore.io.rerun import RerunSink

    scenario = load_drive_scenario(args.scenario)
    rerun = None
    if args.rerun and args.rerun[0] != "none":
        every = max(1, round(scenario.log.rate / scenario.log.preview_rate))
        target = args.rerun[1] if len(args.rerun) > 1 else None
        rerun = RerunSink(args.rerun[0], target, name=scenario.name, entities=DRIVE_ENTITIES, blueprint=drive_blueprint(), every=every)
    result = run_drive(scenario, log_path=args.mcap, log=not args.no_log, rerun=rerun, duration=args.duration)
    for line in result.lines():
        print("  " + line)
    if args.events is not None:
        args.events.parent.mkdir(parents=True, exist_ok=True)
        result.events.write_parquet(args.events)
        print(f"  braking events written to {args.events}")
    return 130 if result.interrupted else 0


def _run(args: argparse.Namespace) -> int:
    from embcore.drive import is_drive_scenario
    from embcore.errors import InputError
    from embcore.run import demo_scenarios, run_scenario
    from embcore.scenario import load_scenario

    if args.scenario is not None and is_drive_scenario(args.scenario):
        return _run_drive(args)

    if args.events is not None:
        raise InputError("input `--events` is for drive-cycle scenarios (a TOML file with a [cycle] table); this run has no braking events")
    scenarios = demo_scenarios() if args.scenario is None else [load_scenario(args.scenario)]
    if len(scenarios) > 1:
        names = ", ".join(s.name for s in scenarios)
        if args.mcap is not None:
            raise InputError(f"input `--mcap` names one log, but the built-in demo runs {len(scenarios)} manoeuvres ({names}), "
                             "each logged to logs/<name>-<UTC timestamp>.mcap; give a scenario file to name its log")
        if args.rerun and args.rerun[0] == "save":
            raise InputError(f"input `--rerun save` names one recording, but the built-in demo runs {len(scenarios)} manoeuvres "
                             f"({names}); use spawn or connect, or give a scenario file")
    if args.no_log and args.mcap is not None:
        raise InputError("inputs `--mcap` and `--no-log` contradict each other: give one")
    if args.scenario is None:
        print("embcore run: built-in closed-loop demo on the full-order EMB (Table 4.3, force loop 1 kHz)")
    for scenario in scenarios:
        rerun = _rerun_sink(args.rerun, scenario.name)
        result = run_scenario(scenario, log_path=args.mcap, log=not args.no_log, rerun=rerun, duration=args.duration)  # type: ignore[arg-type]
        for line in result.lines():
            print("  " + line)
        if result.interrupted:
            return 130
    return 0


def _info(args: argparse.Namespace) -> int:
    from embcore.io import log_info
    from embcore.io.recording import channel_summary, load_channel_map
    from embcore.io.recording.sources import is_embcore_log

    if is_embcore_log(args.log):
        for line in log_info(args.log).lines():
            print(line)
        return 0
    cmap = load_channel_map(args.map) if args.map is not None else None
    source, rows = channel_summary(args.log, cmap.csv if cmap else None, cmap.time_source if cmap else None, cmap.time_unit if cmap else "s")
    print(f"{args.log}: {source.format} recording, {len(rows)} channels")
    for key, value in source.metadata.items():
        if key != "format":
            print(f"  {key}: {value}")
    width = max((len(str(r["name"])) for r in rows), default=4)
    print(f"  {'channel':{width}s}  {'unit':8s} {'group':>5s} {'rate [Hz]':>10s} {'samples':>8s} {'start [s]':>10s} {'end [s]':>10s} {'gaps':>4s}")
    for r in rows:
        group = "" if r["group"] is None else str(r["group"])
        print(f"  {str(r['name']):{width}s}  {str(r['unit']):8s} {group:>5s} {r['rate']:10.6g} {r['samples']:8d} "
              f"{r['start']:10.6g} {r['end']:10.6g} {r['gaps']:4d}")  # fmt: skip
    return 0


def _convert(args: argparse.Namespace) -> int:
    from embcore.io import read_recording
    from embcore.io.recording.convert import convert_recording

    recording = read_recording(args.recording, args.map)
    rerun = _rerun_sink(args.rerun, args.recording.stem)  # a bad --rerun fails before anything is written
    rows = convert_recording(recording, args.out, scenario=args.recording.stem)
    print(f"{args.out}: {rows} rows at {recording.rate:g} Hz, channels {', '.join(c for c in recording.frame.columns if c != 'time')}")
    if rerun is not None:
        columns = {c: recording.frame[c].to_numpy() for c in recording.frame.columns}
        rerun.send(columns)  # type: ignore[attr-defined]
        rerun.close()  # type: ignore[attr-defined]
    return 0


def _validate(args: argparse.Namespace) -> int:
    import json

    from embcore.ident.experiment import experiment_from_recording
    from embcore.ident.replay import plot_replays, replay, replay_table
    from embcore.io import read_recording
    from embcore.scenario import load_params

    experiment = experiment_from_recording(read_recording(args.recording, args.map), segment=args.segment, torque=args.torque)
    specs = args.params or ["nominal"]
    replays = [replay(experiment, load_params(spec), name=str(spec)) for spec in specs]
    if args.json:
        print(json.dumps({"recording": str(args.recording), "replays": replay_table(replays).to_dicts()}))
    else:
        print(f"{args.recording}: open-loop replay of the recorded torque ({experiment.torque.size} samples of {experiment.sample_time:g} s)")
        for r in replays:
            print(f"  {r.name}: clamp-force RMSE {r.rmse_force:.1f} N, speed RMSE {r.rmse_speed:.3g} rad/s")
    if args.plot is not None:
        plot_replays(experiment, replays, args.plot)
        if not args.json:
            print(f"  plot: {args.plot}")
    return 0


def _map_suggest(args: argparse.Namespace) -> int:
    from embcore.io import suggest_map

    print(suggest_map(args.recording), end="")
    return 0


def _segment(text: str) -> tuple[float, float]:
    try:
        start, end = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}; expected T0:T1 in seconds, e.g. 1.5:1.8") from None
    return start, end


def _log_recover(args: argparse.Namespace) -> int:
    from embcore.io import recover_log

    for line in recover_log(args.log, args.out).lines():
        print(line)
    return 0


def _analyze(args: argparse.Namespace) -> int:
    from embcore.analysis import analyze_log, analyze_recording

    if args.map is not None:
        report = analyze_recording(args.log, args.map, against=args.against, plot=args.plot)
    else:
        report = analyze_log(args.log, against=args.against, plot=args.plot)
    for line in report.lines():
        print(line)
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    import json

    from embcore.reproduce import load_all, reproduce

    if args.id == "all":
        return _reproduce_all(args)
    results = [reproduce(args.id, args.out, quick=args.quick)]
    if args.json:
        payload = results[0].to_dict() if len(results) == 1 else {"id": "all", "reproductions": [r.to_dict() for r in results]}
        print(json.dumps(payload, default=float))
    else:
        for r in results:
            print(r.markdown())
    return 0


def _reproduce_all(args: argparse.Namespace) -> int:
    """Every reproduction in chapter order, then the report (also of the finished ones on Ctrl-C)."""
    import json
    import time

    from tqdm import tqdm  # type: ignore[import-untyped]

    from embcore.reproduce import Reproduction, load_all, reproduce
    from embcore.reproduce.report import render_report

    results: list[Reproduction] = []
    seconds: dict[str, float] = {}
    try:
        for identifier in tqdm(list(load_all()), desc="reproduce", unit="item", disable=None, leave=False):
            start = time.perf_counter()
            results.append(reproduce(identifier, args.out, quick=args.quick))
            seconds[identifier] = time.perf_counter() - start
    finally:
        path = render_report(results, args.out, quick=args.quick, seconds=seconds)
    failed = [r.id for r in results if any(i.passed is False for i in r.items)]
    if args.json:
        print(json.dumps({"id": "all", "report": str(path), "reproductions": [r.to_dict() for r in results]}, default=float))
    else:
        checked = sum(i.passed is not None for r in results for i in r.items)
        print(f"{len(results)} reproductions, {checked} checked items, failing: {', '.join(failed) or 'none'}")
        print(f"report: {path} and {path.with_suffix('.html')}")
    return 1 if failed else 0


def _experiment(path: Path, args: argparse.Namespace):  # type: ignore[no-untyped-def]
    """An identification experiment from an embcore log, or from a recording through --map."""
    from embcore.ident.experiment import experiment_from_log, experiment_from_recording, segment_experiment
    from embcore.io import read_recording
    from embcore.io.recording.sources import is_embcore_log

    if args.map is None and is_embcore_log(path):
        experiment = experiment_from_log(path, torque_noise_std=args.torque_noise)
        return experiment if args.segment is None else segment_experiment(experiment, *args.segment)
    return experiment_from_recording(read_recording(path, args.map), segment=args.segment, name=path.name)


def _identify(args: argparse.Namespace) -> int:
    import json
    import warnings
    from dataclasses import replace

    import numpy as np
    import polars as pl

    from embcore.errors import InputError
    from embcore.ident import IDENTIFIED, estimate_pem_pooled, estimators
    from embcore.ident.experiment import simulate_experiment_logs
    from embcore.ident.model import WEAK_RELATIVE_BOUND
    from embcore.ident.study import run_study

    paths = list(args.logs)
    if args.out is not None and not args.simulate:
        raise InputError("input `--out` is the folder of the experiments --simulate N writes; without --simulate nothing is written there")
    if args.simulate:
        paths += simulate_experiment_logs(args.simulate, args.out or Path("logs/ident"), seed=args.seed)
    if not paths:
        raise InputError("give one or more experiment logs, or --simulate N")
    experiments = [_experiment(p, args) for p in paths]
    notes: list[str] = []
    pooled_noise = None
    if args.method == "pem" and len(experiments) > 1:
        # The torque noise is a property of the rig: estimate it from all records at once.
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            pooled_noise = estimate_pem_pooled([(e.torque, e.measurements) for e in experiments]).torque_noise_std
        notes.extend(f"pooled PEM: {w.message}" for w in caught)
    estimator = estimators(pooled_noise)[args.method]

    def fit(experiment):  # type: ignore[no-untyped-def]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            result = estimator(experiment)
        notes.extend(f"{experiment.name}: {w.message}" for w in caught)
        return result

    study = run_study(experiments, fit, name=args.method.upper())
    relative = study.standard_errors.mean(axis=0) / np.abs(study.estimates.mean(axis=0))
    weak = [n for n, r in zip(IDENTIFIED, relative) if r > WEAK_RELATIVE_BOUND]
    table = study.to_polars().with_columns(log=pl.Series([str(p) for p in paths for _ in IDENTIFIED]))
    if args.parquet is not None:
        table.write_parquet(args.parquet)
    summary = replace(study, weak=weak).summary().drop("truth", "mean_over_truth") if len(paths) > 1 else None
    if args.json:
        estimates = [
            {"log": str(p), "p_bar": dict(zip(IDENTIFIED, e.tolist())), "standard_error": dict(zip(IDENTIFIED, se.tolist())), "at_bound": b}
            for p, e, se, b in zip(paths, study.estimates, study.standard_errors, study.at_bound)
        ]  # fmt: skip
        payload = {"method": args.method, "estimates": estimates, "weak": weak, "notes": notes, "torque_noise_std": pooled_noise}
        if summary is not None:
            payload["summary"] = summary.to_dicts()
        print(json.dumps(payload))
        return 0
    with pl.Config(tbl_rows=30, tbl_cols=12, float_precision=5):
        print(f"{args.method.upper()} estimates, normalised to Table 3.1 (p̄ = p / p_nom), Cramér–Rao standard errors:")
        print(table.select("log", "parameter", "p_bar", "standard_error", "at_bound"))
        if summary is not None:
            print(f"Over the {len(paths)} experiments:")
            print(summary)
    print("weakly identifiable (standard error > 15 % of the value): " + (", ".join(weak) or "none"))
    if pooled_noise is not None:
        print(f"torque-noise std from all {len(paths)} records (pooled PEM): {pooled_noise:.4g} N·m")
    for note in notes:
        print("note:", note)
    return 0


def _batch(args: argparse.Namespace) -> int:
    import polars as pl

    from embcore.batch import EndOfLineStudy, ScenarioStudy, StepStudy, SweepStudy, run_batch
    from embcore.batch.studies import ManufacturingSpread
    from embcore.errors import InputError
    from embcore.ident.experiment import step_force

    spread = ManufacturingSpread(args.stiffness_spread, args.friction_spread, args.motor_spread)
    study: StepStudy | SweepStudy | EndOfLineStudy | ScenarioStudy
    if args.kind == "monte-carlo":
        study = StepStudy(units=args.units, seed=args.seed, spread=spread, target=args.target)
    elif args.kind == "sweep":
        study = SweepStudy(args.parameter, tuple(args.scales), seed=args.seed, target=args.target)
    elif args.kind == "eol":
        reference = tuple(float(v) for v in step_force(15e3, 0.3)) if args.step_experiment else EndOfLineStudy.designed_reference(0.3)
        study = EndOfLineStudy(reference, units=args.units, seed=args.seed, method=args.method, spread=spread)
    else:
        if not args.scenarios:
            raise InputError("embcore batch scenarios needs one or more scenario files")
        study = ScenarioStudy(tuple(str(p) for p in args.scenarios), seed=args.seed)
    result = run_batch(study, workers=args.workers, scheduler=args.scheduler, progress=True)
    table = result.table
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        table.write_parquet(args.out)
    failed = result.failures.height
    print(f"embcore batch {args.kind}: {table.height} items in {result.wall_time:.2f} s "
          f"({result.throughput:.1f} items/s, workers: {result.workers}), {failed} failed")  # fmt: skip
    with pl.Config(tbl_rows=12, tbl_cols=10):
        print(table.drop("seconds").describe() if table.height > 1 else table)
    for row in result.failures.head(5).iter_rows(named=True):
        print(f"  item {row['index']}: {row['error']}")
    if args.out is not None:
        print(f"results: {args.out}")
    return 0


def _export_fmu(args: argparse.Namespace) -> int:
    import zipfile

    from embcore.fmu import build_controller, export_fmu, fmu_variables
    from embcore.scenario import load_params

    params = load_params(args.params)
    controller = None
    if args.kind == "closed-loop":
        controller = build_controller(args.controller, params, control_rate=args.control_rate, table=args.table)
    path = export_fmu(
        args.out, args.kind, params=params, controller=controller, fmi_version=args.fmi, input=args.input, friction=args.friction,
        control_rate=args.control_rate, table=args.table, step_size=args.step_size, stop_time=args.stop_time,
    )  # fmt: skip
    with zipfile.ZipFile(path) as fmu:
        variables = fmu_variables(fmu.read("resources/embcore.config"))
    parameters = sum(v.causality == "parameter" for v in variables)
    print(f"{path}: FMI {args.fmi}.0 co-simulation, {args.kind}; {parameters} parameters, "
          f"inputs {', '.join(v.name for v in variables if v.causality == 'input')}; "
          f"outputs {', '.join(v.name for v in variables if v.causality == 'output')}")  # fmt: skip
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``embcore`` command."""
    parser = argparse.ArgumentParser(prog="embcore", description=__doc__)
    parser.add_argument("--version", action="version", version=f"embcore {__version__} (git {__git_hash__})")
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="run an open-loop clamp/hold/release manoeuvre and summarise it")
    demo.add_argument("--parquet", type=Path, default=None, help="also write the trajectory to this parquet file")
    demo.set_defaults(handler=_demo)
    run = commands.add_parser("run", help="run a scenario (the built-in demo without one), log it as MCAP, print metrics")
    run.add_argument("scenario", nargs="?", type=Path, default=None, help="scenario TOML file (see scenarios/)")
    run.add_argument("--mcap", type=Path, default=None, help="log path, must not exist (default logs/<scenario>-<UTC timestamp>[-N].mcap)")
    run.add_argument("--no-log", action="store_true", help="do not write an MCAP log")
    run.add_argument("--rerun", nargs="+", metavar=("MODE", "TARGET"), default=None,
                     help="none | spawn | save PATH.rrd | connect URL")
    run.add_argument("--duration", type=float, default=None, help="override the scenario's duration [s]")
    run.add_argument("--events", type=Path, default=None, help="drive cycles: write the braking-event table to this parquet file")
    run.set_defaults(handler=_run)
    batch = commands.add_parser("batch", help="fleets and sweeps: many units or scenarios on a process pool or a Dask cluster")
    batch.add_argument("kind", choices=["monte-carlo", "sweep", "eol", "scenarios"],
                       help="monte-carlo: step responses over manufacturing spread; sweep: one parameter scaled; "
                            "eol: end-of-line identification of N units; scenarios: the given scenario files")
    batch.add_argument("scenarios", nargs="*", type=Path, help="scenario files (kind scenarios)")
    batch.add_argument("--units", type=int, default=200, help="units (monte-carlo, eol; default 200)")
    batch.add_argument("--seed", type=int, default=0, help="study seed; item i uses SeedSequence(seed, spawn_key=(i,))")
    batch.add_argument("--workers", type=int, default=None, help="local processes (default: CPU count; 1: in this process)")
    batch.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead")
    batch.add_argument("--out", type=Path, default=None, help="write the result table to this parquet file")
    batch.add_argument("--target", type=float, default=20e3, help="step target [N] (monte-carlo, sweep)")
    batch.add_argument("--parameter", default="k2", help="Params field to scale (sweep)")
    batch.add_argument("--scales", type=float, nargs="+", default=[0.8, 0.9, 1.0, 1.25, 1.5], help="scale factors (sweep; default 0.8 0.9 1 1.25 1.5: k2 below ≈ 0.8× makes the curve peak below Fcl_max)")
    batch.add_argument("--method", choices=["oem", "pem"], default="oem", help="estimator (eol)")
    batch.add_argument("--step-experiment", action="store_true", help="eol: a 15 kN step instead of the D-optimal design")
    batch.add_argument("--stiffness-spread", type=float, default=0.05, help="relative std of the stiffness (k1, k2)")
    batch.add_argument("--friction-spread", type=float, default=0.10, help="relative std of TC, Ts0, Tv, mu_s")
    batch.add_argument("--motor-spread", type=float, default=0.02, help="relative std of Kt, Rm")
    batch.set_defaults(handler=_batch)
    rep = commands.add_parser("reproduce", help="regenerate a thesis figure or table (e.g. fig5.10, table5.2, all)")
    rep.add_argument("id", help="reproduction id, or 'all'")
    rep.add_argument("--json", action="store_true", help="print the numbers as one JSON object")
    rep.add_argument("--quick", action="store_true", help="smaller sweeps (for CI)")
    rep.add_argument("--out", type=Path, default=Path("logs/report"), help="report folder (default logs/report)")
    rep.set_defaults(handler=_reproduce)
    info = commands.add_parser("info", help="summarise an MCAP log, or a recording's channels, rates, units and gaps")
    info.add_argument("log", type=Path, help="an embcore log or a recording (MDF, CSV, parquet, MCAP)")
    info.add_argument("--map", type=Path, default=None, help="channel map (for a CSV's delimiter, decimal mark and time column)")
    info.set_defaults(handler=_info)
    convert = commands.add_parser("convert", help="a rig recording as an embcore MCAP log (and a rerun .rrd)")
    convert.add_argument("recording", type=Path)
    convert.add_argument("--map", type=Path, required=True, help="channel map (TOML)")
    convert.add_argument("-o", "--out", type=Path, required=True, help="the embcore log to write (must not exist)")
    convert.add_argument("--rerun", nargs="+", default=None, metavar="MODE", help="also send to rerun: save PATH, spawn, connect URL")
    convert.set_defaults(handler=_convert)
    validate = commands.add_parser("validate", help="replay a recording's torque through the model (open loop, Figs. 4.6-4.7): force and speed RMSE per parameter set")
    validate.add_argument("recording", type=Path)
    validate.add_argument("--map", type=Path, required=True, help="channel map (TOML)")
    validate.add_argument("--params", action="append", default=None, metavar="P",
                          help="preset (nominal, optimised) or TOML with a [plant] table; repeat to compare (default nominal)")
    validate.add_argument("--segment", type=_segment, default=None, metavar="T0:T1", help="replay this stretch [s]")
    validate.add_argument("--torque", choices=["mean", "held"], default="mean",
                          help="torque per sample: mean over the sample (fast channel) or the value held from its instant")
    validate.add_argument("--plot", type=Path, default=None, help="write the measured and replayed traces to this PNG")
    validate.add_argument("--json", action="store_true", help="print the fits as JSON")
    validate.set_defaults(handler=_validate)
    mapping = commands.add_parser("map", help="channel maps of rig recordings (suggest)")
    map_commands = mapping.add_subparsers(dest="map_command", required=True)
    suggest = map_commands.add_parser("suggest", help="print a starting channel map from a recording's channel names and units")
    suggest.add_argument("recording", type=Path)
    suggest.set_defaults(handler=_map_suggest)
    analyze = commands.add_parser("analyze", help="metrics of a log (optionally against another), PNG plots")
    analyze.add_argument("log", type=Path)
    analyze.add_argument("--against", type=Path, default=None, help="second log or recording: normalised RMSE of one against the other")
    analyze.add_argument("--map", type=Path, default=None, help="channel map: LOG is a rig recording (MDF, CSV, parquet, MCAP)")
    analyze.add_argument("--plot", action="store_true", help="write PNG plots next to the log")
    analyze.set_defaults(handler=_analyze)
    log = commands.add_parser("log", help="repair MCAP logs (recover)")
    log_commands = log.add_subparsers(dest="log_command", required=True)
    recover = log_commands.add_parser("recover", help="rewrite the intact prefix of a killed or damaged log as a complete MCAP file")
    recover.add_argument("log", type=Path, help="the broken log")
    recover.add_argument("-o", "--out", type=Path, required=True, help="the new log (must not exist)")
    recover.set_defaults(handler=_log_recover)
    export = commands.add_parser("export", help="export a model for other tools (fmu)")
    export_commands = export.add_subparsers(dest="export_command", required=True)
    fmu = export_commands.add_parser("fmu", help="a co-simulation FMU (FMI 3.0 or 2.0) of the plant, the closed loop or a controller")
    fmu.add_argument("kind", choices=["plant", "closed-loop", "ntoc", "pi", "nmpc", "explicit-mpc", "lpv", "afc"],
                     help="plant: torque in; closed-loop: plant + --controller, force reference in; ntoc … explicit-mpc: "
                          "that controller alone; lpv, afc: that judder compensator alone (the thesis' design)")
    fmu.add_argument("-o", "--out", type=Path, required=True, help="the .fmu file to write")
    fmu.add_argument("--fmi", type=int, choices=[3, 2], default=3, help="FMI version (default 3)")
    fmu.add_argument("--input", choices=["torque", "voltage"], default="torque",
                     help="plant: driven by the torque reference (PI current loop) or the voltage (loop off)")
    fmu.add_argument("--params", default="optimised", help="preset (nominal, optimised) or TOML with a [plant] table (default optimised)")
    fmu.add_argument("--controller", choices=["ntoc", "pi", "nmpc", "explicit-mpc"], default="ntoc", help="the closed loop's controller (default ntoc)")
    fmu.add_argument("--table", type=Path, default=None, help="the explicit MPC's table file (.embt)")
    fmu.add_argument("--friction", choices=["karnopp", "smooth"], default="karnopp", help="the plant's friction model (default karnopp)")
    fmu.add_argument("--control-rate", type=float, default=None, help="controller sample rate [Hz] (default: the controller's own, 1000 for NTOC and PI, 250 for the MPCs)")
    fmu.add_argument("--step-size", type=float, default=None, help="default communication step [s] (default 1 ms; a controller's sample period)")
    fmu.add_argument("--stop-time", type=float, default=1.0, help="default stop time [s] (default 1)")
    fmu.set_defaults(handler=_export_fmu)
    ident = commands.add_parser("identify", help="estimate friction and stiffness parameters from experiment logs (Ch. 4)")
    ident.add_argument("logs", nargs="*", type=Path, help="closed-loop MCAP logs of identification experiments, or recordings with --map")
    ident.add_argument("--map", type=Path, default=None, help="channel map (TOML) of the recordings (MDF, CSV, parquet, MCAP)")
    ident.add_argument("--segment", type=_segment, default=None, metavar="T0:T1", help="identify from this stretch [s] of each recording")
    ident.add_argument("--method", choices=["oem", "pem"], default="oem", help="output-error (4.12) or prediction-error (4.18)")
    ident.add_argument("--simulate", type=int, default=0, metavar="N",
                       help="first simulate N seeded experiments (0.3 s D-optimal design, Table 4.3 truth) into --out")
    ident.add_argument("--out", type=Path, default=None, help="folder for --simulate (default logs/ident)")
    ident.add_argument("--seed", type=int, default=0, help="first seed for --simulate")
    ident.add_argument("--torque-noise", type=float, default=None,
                       help="torque-sensor noise std to add [N·m] (default: the log's ident.torque_noise_std, else 0)")
    ident.add_argument("--json", action="store_true", help="print the summary as JSON")
    ident.add_argument("--parquet", type=Path, default=None, help="write every estimate to this parquet file")
    ident.set_defaults(handler=_identify)
    args = parser.parse_args(argv)
    from embcore.errors import EmbcoreError

    try:
        return int(args.handler(args))
    except EmbcoreError as error:
        print(f"embcore {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
