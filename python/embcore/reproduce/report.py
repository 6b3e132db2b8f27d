"""The reproduction report: ``embcore reproduce all [--quick]`` renders every reproduction into
one folder, ``index.md`` and ``index.html``: a summary, then each thesis figure and table with our
plot beside the thesis' published numbers, the tolerance and pass/fail, and the errata (numbers
that do not reproduce in simulation, with the measured value and the reason; printed equations
read differently)."""

from __future__ import annotations

import datetime as _dt
import html
from collections.abc import Sequence
from pathlib import Path

from . import Reproduction, cell
from .errata import READINGS

__all__ = ["render_report"]


def _counts(rep: Reproduction) -> tuple[int, int, int]:
    passed = sum(i.passed is True for i in rep.items)
    failed = sum(i.passed is False for i in rep.items)
    return passed, failed, len(rep.items) - passed - failed


def report_markdown(results: Sequence[Reproduction], *, quick: bool, seconds: dict[str, float]) -> str:
    """The report as markdown; images are linked relative to the report folder."""
    from embcore import __version__

    total = [sum(c) for c in zip(*(_counts(r) for r in results))] if results else [0, 0, 0]
    failing = [r.id for r in results if _counts(r)[1]]
    lines = [
        "# embcore: reproduction of C. F. Lee (2013)",
        "",
        f"embcore {__version__}, {'quick' if quick else 'full'} settings, "
        f"{_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}. "
        f"{len(results)} reproductions: {total[0]} checked items pass, {total[1]} fail, {total[2]} reported beside the thesis.",
        "",
        "Failing: " + (", ".join(failing) if failing else "none") + ".",
        "",
        "| id | title | pass | fail | reported | time [s] |",
        "|---|---|---|---|---|---|",
    ]
    for r in results:
        p, f, n = _counts(r)
        lines.append(f"| [{r.id}](#{_anchor(r.id)}) | {cell(r.title)} | {p} | {f} | {n} | {seconds.get(r.id, float('nan')):.1f} |")
    lines += ["", "[Errata](#errata)", ""]
    for r in results:
        lines += [f'<a id="{_anchor(r.id)}"></a>', "", f"## {r.id}: {r.title}", "", *r.item_table(), ""]
        lines += [*r.notes, ""] if r.notes else []
        lines += [f"![{r.id} {f}]({r.id}/{f})" for f in r.files if f.endswith(".png")]
        data = [f"[{f}]({r.id}/{f})" for f in r.files if not f.endswith(".png")]
        lines += ["", "Data: " + ", ".join(data)] if data else []
        lines.append("")
    lines += ['<a id="errata"></a>', "", "## Errata", "", "### Published numbers that do not reproduce in simulation", ""]
    rows = [(r.id, e) for r in results for e in r.errata]
    if rows:
        lines += ["| id | published | thesis | ours | reason |", "|---|---|---|---|---|"]
        lines += [f"| {rid} | {cell(e.name)} | {cell(e.thesis)} | {cell(e.ours)} | {cell(e.reason)} |" for rid, e in rows]
    else:
        lines.append("None recorded in this run.")
    lines += ["", "### Printed equations and numbers read differently (docs/modelling/errata.md#printed-equations-and-numbers-read-differently)", "",
              "| where | printed | read as | reason |", "|---|---|---|---|"]
    lines += [f"| {cell(x.where)} | {cell(x.printed)} | {cell(x.read_as)} | {cell(x.reason)} |" for x in READINGS]
    return "\n".join(lines) + "\n"


def _anchor(identifier: str) -> str:
    return "r-" + identifier.replace(".", "-")


def render_report(results: Sequence[Reproduction], out: Path, *, quick: bool, seconds: dict[str, float]) -> Path:
    """Write ``out/index.md`` and ``out/index.html``; returns the markdown's path."""
    import markdown

    text = report_markdown(results, quick=quick, seconds=seconds)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "index.md"
    path.write_text(text)
    body = markdown.markdown(text, extensions=["tables"])
    style = (
        "body{font-family:sans-serif;max-width:70em;margin:auto;padding:1em}"
        "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #bbb;padding:2px 6px}"
        "img{max-width:100%}"
    )
    (out / "index.html").write_text(
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape('embcore reproduction report')}</title>"
        f"<style>{style}</style></head><body>{body}</body></html>\n"
    )
    return path
