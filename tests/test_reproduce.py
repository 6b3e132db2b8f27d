"""Thesis reproductions (quick versions): ``embcore reproduce all --quick`` runs every item once
and writes the report; every checked item passes; JSON is well-formed."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

import pytest

from embcore.cli import main
from embcore.errors import InputError
from embcore.reproduce import load_all, reproduce
from embcore.reproduce.errata import READINGS

# fig5.17 runs 40 plants here; the full 1000-plant study is `embcore reproduce fig5.17`.
CHECKED = [
    "fig5.17",
    "gains", "fig5.1", "fig5.2", "fig5.5", "fig5.10", "fig5.13", "fig5.14", "fig5.15", "fig5.16", "fig5.20", "table5.2",
    "fig4.1", "fig4.2", "table4.1", "table4.2", "table4.3", "fig4.6", "fig4.7", "fig4.9",
    "fig6.3", "table6.1", "fig6.4", "fig6.5", "fig6.6", "fig6.7", "fig6.8", "table6.2", "fig6.10", "fig6.11", "fig6.12",
    "lpv.online", "lpv.switching", "lpv.sensing",
    "fig5.24", "fig5.25", "fig5.26", "fig5.27", "fig5.28", "table5.3", "empc.tables", "empc.memory",
    "fig7.2", "fig7.3", "fig7.4", "fig7.5", "fig7.7", "table7.1", "fig7.8", "afc.sensing",
]


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """``embcore reproduce all --quick --json``, once for the module."""
    out = tmp_path_factory.mktemp("report")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main(["reproduce", "all", "--quick", "--json", "--out", str(out)])
    payload = json.loads(printed.getvalue())
    assert code == 0, [r["id"] for r in payload["reproductions"] if any(i["pass"] is False for i in r["items"])]
    return out, {r["id"]: r for r in payload["reproductions"]}


@pytest.mark.parametrize("identifier", CHECKED)
def test_reproduction_passes(identifier: str, report: tuple[Path, dict[str, Any]]) -> None:
    out, results = report
    result = results[identifier]
    failed = [i["name"] for i in result["items"] if i["pass"] is False]
    assert not failed, failed
    assert any(i["pass"] for i in result["items"])
    folder = out / identifier
    assert (folder / "index.md").read_text().startswith(f"# {identifier}")
    for name in result["files"]:
        assert (folder / name).stat().st_size > 1000


def test_the_report_lists_every_item_and_the_errata(report: tuple[Path, dict[str, Any]]) -> None:
    out, results = report
    assert list(results) == list(load_all())
    text = (out / "index.md").read_text()
    html = (out / "index.html").read_text()
    for identifier, result in results.items():
        assert f"## {identifier}: " in text
        for item in result["items"]:
            assert item["name"].replace("|", "\\|") in text
        for name in result["files"]:
            tag = "src" if name.endswith(".png") else "href"
            assert f"{identifier}/{name}" in text and f'{tag}="{identifier}/{name}"' in html
    errata = [e for r in results.values() for e in r["errata"]]
    assert errata and all(e["reason"] and e["thesis"] is not None for e in errata)
    assert "## Errata" in text and all(r.printed in text for r in READINGS)
    assert "<table>" in html


def test_cli_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "gains", "--json", "--quick", "--out", str(tmp_path)]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["id"] == "gains"
    assert {"name", "thesis", "ours", "tolerance", "pass"} <= set(payload["items"][0])


def test_unknown_id_is_named(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="fig9.99"):
        reproduce("fig9.99", tmp_path)
