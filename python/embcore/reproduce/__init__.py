"""Thesis reproductions: ``embcore reproduce ID [--json] [--quick]``.

Each reproduction regenerates one thesis figure or table in simulation, writes a PNG and a
markdown table under ``<out>/<id>/`` and returns its items: the thesis' value, ours, the
tolerance and pass/fail (``--json`` prints them as one object).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

__all__ = ["Erratum", "Item", "Reproduction", "REGISTRY", "MODULES", "cell", "load_all", "reproduce"]

#: The modules that register reproductions, imported by :func:`load_all`.
MODULES = ("ch3", "ch4", "ch5", "ch5_bandwidth", "ch5_time_optimal", "ch5_mpc", "ch5_empc", "ch6", "ch6_experiments", "ch6_beyond", "ch7", "ch7_experiments", "ch7_beyond")


@dataclass(frozen=True)
class Item:
    """One checked number: ``pass`` is None for a reported (unchecked) value."""

    name: str
    thesis: float | str | None
    ours: float | str
    tolerance: str
    passed: bool | None

    def to_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["pass"] = d.pop("passed")
        return d


@dataclass(frozen=True)
class Erratum:
    """A published number that does not reproduce in simulation, and why."""

    name: str
    thesis: float | str
    ours: float | str
    reason: str

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


@dataclass
class Reproduction:
    """What one reproduction produced."""

    id: str
    title: str
    items: list[Item] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    errata: list[Erratum] = field(default_factory=list)

    def add(
        self, name: str, thesis: float | str | None, ours: float | str, tolerance: str, passed: bool | None,
        *, erratum: str | None = None,
    ) -> None:
        """One item; ``erratum`` (the reason) also lists it among the published numbers that do
        not reproduce (it needs the thesis' value)."""
        self.items.append(Item(name, thesis, ours, tolerance, None if passed is None else bool(passed)))
        if erratum is not None:
            if thesis is None:
                raise ValueError(f"erratum {name!r} needs the thesis' value")
            self.erratum(name, thesis, ours, erratum)

    def erratum(self, name: str, thesis: float | str, ours: float | str, reason: str) -> None:
        """Record a published number that simulation does not reproduce (for the report's errata)."""
        self.errata.append(Erratum(name, thesis, ours, reason))

    def to_dict(self) -> dict[str, object]:
        return {
            "id": self.id, "title": self.title, "items": [i.to_dict() for i in self.items], "files": self.files,
            "errata": [e.to_dict() for e in self.errata],
        }

    def item_table(self) -> list[str]:
        """The items as markdown table lines."""
        lines = ["| item | thesis | ours | tolerance | pass |", "|---|---|---|---|---|"]
        for i in self.items:
            verdict = "—" if i.passed is None else ("pass" if i.passed else "**FAIL**")
            lines.append(f"| {cell(i.name)} | {cell(i.thesis)} | {cell(i.ours)} | {cell(i.tolerance)} | {verdict} |")
        return lines

    def errata_table(self) -> list[str]:
        """The errata as markdown table lines (none: empty)."""
        if not self.errata:
            return []
        rows = [f"| {cell(e.name)} | {cell(e.thesis)} | {cell(e.ours)} | {cell(e.reason)} |" for e in self.errata]
        return ["| published | thesis | ours | reason |", "|---|---|---|---|", *rows]

    def markdown(self) -> str:
        lines = [f"# {self.id}: {self.title}", "", *self.item_table()]
        lines += ["", *self.notes, *(f"![{f}]({f})" for f in self.files if f.endswith(".png"))]
        if self.errata:
            lines += ["", "## Errata", "", *self.errata_table()]
        return "\n".join(lines) + "\n"


def cell(value: object) -> str:
    """A markdown table cell: floats to 4 significant digits, None as a dash, pipes escaped."""
    text = f"{value:.4g}" if isinstance(value, float) else ("—" if value is None else str(value))
    return text.replace("|", "\\|")


Runner = Callable[[Path, bool], Reproduction]
REGISTRY: dict[str, Runner] = {}


def register(identifier: str) -> Callable[[Runner], Runner]:
    def wrap(f: Runner) -> Runner:
        REGISTRY[identifier] = f
        return f

    return wrap


def load_all() -> dict[str, Runner]:
    """Import every module in :data:`MODULES` (registering its items); the registry in chapter
    order (the order of :data:`MODULES`, then of registration within a module)."""
    from importlib import import_module

    for name in MODULES:
        import_module(f"embcore.reproduce.{name}")
    rank = {f"embcore.reproduce.{name}": i for i, name in enumerate(MODULES)}
    order = sorted(REGISTRY.items(), key=lambda kv: rank.get(kv[1].__module__, len(MODULES)))
    return dict(order)


def reproduce(identifier: str, out: Path, quick: bool = False) -> Reproduction:
    """Run one reproduction and write its PNG and markdown under ``out/identifier``."""
    from embcore.errors import InputError

    load_all()

    if identifier not in REGISTRY:
        raise InputError(f"input `ID` = {identifier!r} is unknown; allowed: {', '.join(sorted(REGISTRY))}")
    folder = out / identifier
    folder.mkdir(parents=True, exist_ok=True)
    result = REGISTRY[identifier](folder, quick)
    (folder / "index.md").write_text(result.markdown())
    return result
