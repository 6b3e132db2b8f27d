"""Thesis reproductions (quick versions): every checked item passes, JSON is well-formed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from embcore.cli import main
from embcore.errors import InputError
from embcore.reproduce import reproduce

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


@pytest.mark.parametrize("identifier", CHECKED)
def test_reproduction_passes(identifier: str, tmp_path: Path) -> None:
    result = reproduce(identifier, tmp_path, quick=True)
    failed = [i.name for i in result.items if i.passed is False]
    assert not failed, failed
    assert any(i.passed for i in result.items)
    folder = tmp_path / identifier
    assert (folder / "index.md").read_text().startswith(f"# {identifier}")
    for name in result.files:
        assert (folder / name).stat().st_size > 1000


def test_cli_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "gains", "--json", "--quick", "--out", str(tmp_path)]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["id"] == "gains"
    assert {"name", "thesis", "ours", "tolerance", "pass"} <= set(payload["items"][0])


def test_unknown_id_is_named(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="fig9.99"):
        reproduce("fig9.99", tmp_path)
