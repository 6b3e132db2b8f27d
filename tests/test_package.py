"""Packaging: the CLI demo, the hand-written stubs, the typed package."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

import embcore
from embcore.cli import main
from embcore.demo import clamp_hold_release


def test_demo_shows_clamping_self_locking_and_release() -> None:
    _, s = clamp_hold_release()
    assert 0.0 < s.contact_time < 0.05
    assert s.peak_force > 10_000.0
    assert s.hold_duration > 0.1 and s.held_force_drift == 0.0
    assert s.release_time < 0.52
    assert s.max_voltage <= 42.0


def test_cli_demo_prints_and_writes_parquet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo.parquet"
    assert main(["demo", "--parquet", str(out)]) == 0
    assert "self-locking" in capsys.readouterr().out
    assert pl.read_parquet(out).height == 518


def test_cli_run_prints_metrics_and_writes_logs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run"]) == 0
    printed = capsys.readouterr().out
    assert "rise_ms" in printed and "nIAE_%" in printed
    logs = sorted((tmp_path / "logs").glob("demo-*.mcap"))
    assert len(logs) == 3
    frames = [embcore.read_log(p) for p in logs]
    assert max(f["clamp_force"].max() for f in frames) > 19e3


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["run", "--mcap", "{tmp}/demo.mcap"], "manoeuvres"),
        (["run", "--rerun", "save", "{tmp}/demo.rrd"], "manoeuvres"),
        (["run", "scenarios/ntoc-step.toml", "--no-log", "--mcap", "{tmp}/step.mcap"], "--no-log"),
        (["run", "scenarios/ntoc-step.toml", "--events", "{tmp}/events.parquet"], "drive-cycle"),
        (["identify", "{tmp}/none.mcap", "--out", "{tmp}/ident"], "--simulate"),
    ],
)
def test_an_output_flag_that_cannot_be_honoured_is_refused(
    argv: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every output flag writes what it names or the command stops before running: never a
    silent ignore (the demo runs three manoeuvres, so one named log or recording cannot hold it)."""
    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    assert says in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_version_names_the_commit_the_build_was_made_from() -> None:
    done = subprocess.run([sys.executable, "-m", "embcore", "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    match = re.fullmatch(r"embcore (\S+) \(git ([0-9a-f]{40})(-dirty)?\)\n", done.stdout)
    assert match is not None, done.stdout
    assert match[1] == embcore.__version__
    root = Path(__file__).resolve().parents[1]
    if (root / ".git").exists():
        known = subprocess.run(["git", "cat-file", "-e", f"{match[2]}^{{commit}}"], cwd=root, capture_output=True)
        assert known.returncode == 0, f"{match[2]} is not a commit of this repository"


def test_console_script_help() -> None:
    done = subprocess.run([sys.executable, "-m", "embcore", "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "demo" in done.stdout and "run" in done.stdout


def test_stubs_match_the_extension() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "embcore._core"], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_package_is_typed() -> None:
    root = Path(embcore.__file__).parent
    assert (root / "py.typed").exists() and (root / "_core.pyi").exists()


def test_stub_docstrings_are_the_extensions_own() -> None:
    """The API reference renders ``_core.pyi``; where the Rust binding has a doc comment, the
    stub's docstring is that comment (whitespace aside), so the two cannot drift apart."""
    import ast
    import inspect

    from embcore import _core

    def runtime(path: list[str]) -> str | None:
        obj: object = _core
        for part in path:
            obj = inspect.getattr_static(obj, part) if isinstance(obj, type) else getattr(obj, part)
        if isinstance(obj, (staticmethod, classmethod)):
            obj = obj.__func__
        return inspect.cleandoc(obj.__doc__) if obj.__doc__ and obj.__doc__.strip() else None

    stub = ast.parse((Path(embcore.__file__).parent / "_core.pyi").read_text(encoding="utf-8"))
    differ, compared = [], 0

    def visit(body: list[ast.stmt], prefix: list[str]) -> None:
        nonlocal compared
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
                path = [*prefix, node.name]
                theirs, ours = runtime(path), ast.get_docstring(node)
                if theirs is not None and ours is not None and not theirs.startswith(("int(", "str(", "float(")):
                    compared += 1
                    if " ".join(theirs.split()) != " ".join(ours.replace("'''", '"""').split()):
                        differ.append(".".join(path))
                if isinstance(node, ast.ClassDef):
                    visit(node.body, path)

    visit(stub.body, [])
    assert compared > 50
    assert not differ, f"stub docstrings that differ from the binding's doc comment: {differ}"
