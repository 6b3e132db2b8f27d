"""Layering: no import cycle between the modules of either language.

Python: every module of ``python/embcore/`` is parsed with :mod:`ast`. Every ``import`` counts,
at module level and inside functions (``if TYPE_CHECKING:`` blocks too); relative imports are
resolved. ``from pkg import name`` is an edge to ``pkg.name`` when that is a module, else to
``pkg``; the parent packages that Python imports on the way (``embcore/__init__.py`` before
``embcore.params``) are not edges. Imports built at run time (``importlib.import_module``) are
not seen.

Rust: every ``rust/**/*.rs`` is read with its comments and literals blanked. Every path that
starts with ``crate::``, ``super::`` or ``self::`` counts: in ``use`` declarations (grouped
``use crate::{a::b, c::{d, e}}`` included) and written out in code (``super::prediction::tanh(x)``).
Paths inside ``#[cfg(test)] mod tests { … }`` count too: a test module compiles into the file it
sits in, so its imports are that file's. A path maps to the file of the deepest module it names
(``crate::a::b::Item`` → ``rust/a/b.rs`` or ``rust/a/b/mod.rs``, else ``rust/a.rs`` …, ``lib.rs``
for the crate root); a file naming itself is no edge, and neither ``pub mod x;`` (it declares
a module) nor ``pub(in crate::a)`` (a visibility) imports anything.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = ROOT / "python"
RUST = ROOT / "rust"

Graph = dict[str, set[str]]


# --------------------------------------------------------------------------------------------
# cycles


def find_cycles(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """The cycles of ``graph`` (self-edges ignored), each as ``[a, b, …, a]``, sorted: in every
    strongly connected component of more than one node, the shortest cycle through its first
    node, then through each node that no cycle listed so far passes."""
    nodes = sorted(set(graph) | {t for targets in graph.values() for t in targets})
    edges = {n: sorted(t for t in graph.get(n, ()) if t != n) for n in nodes}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def connect(node: str) -> None:  # Tarjan
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in edges[node]:
            if target not in index:
                connect(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for node in nodes:
        if node not in index:
            connect(node)
    cycles = []
    for component in components:
        covered: set[str] = set()
        for node in component:
            if node not in covered:
                cycles.append(_cycle_through(node, edges, set(component)))
                covered.update(cycles[-1])
    return sorted(cycles)


def _cycle_through(start: str, edges: Mapping[str, list[str]], component: set[str]) -> list[str]:
    """The shortest cycle through ``start`` inside its component (breadth-first)."""
    came_from: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for node in frontier:
            for target in edges[node]:
                if target == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(came_from[path[-1]])
                    return [start, *reversed(path[:-1]), start]
                if target in component and target not in came_from:
                    came_from[target] = node
                    following.append(target)
        frontier = following
    raise AssertionError(f"no cycle through {start} in {sorted(component)}")  # pragma: no cover


def _report(cycles: list[list[str]]) -> str:
    return "import cycles:\n" + "\n".join("  " + " → ".join(c) for c in cycles)


# --------------------------------------------------------------------------------------------
# Python


def python_modules(root: Path = PYTHON, package: str = "embcore") -> dict[str, Path]:
    """Dotted module name → source (``.py``; a ``.pyi`` stub stands for an extension module)."""
    modules: dict[str, Path] = {}
    for path in sorted((root / package).rglob("*.py*")):
        if path.suffix not in (".py", ".pyi"):
            continue
        parts = path.relative_to(root).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        if path.suffix == ".py" or name not in modules:
            modules[name] = path
    return modules


def python_graph(root: Path = PYTHON, package: str = "embcore") -> Graph:
    modules = python_modules(root, package)
    graph: Graph = {}
    for name, path in modules.items():
        if path.suffix != ".py":
            graph[name] = set()
            continue
        here = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    targets.add(_deepest(alias.name, modules))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    package_parts = here.split(".")
                    base = package_parts[: len(package_parts) - node.level + 1]
                    source = ".".join([*base, node.module] if node.module else base)
                else:
                    source = node.module or ""
                for alias in node.names:
                    submodule = f"{source}.{alias.name}"
                    targets.add(submodule if submodule in modules else _deepest(source, modules))
        graph[name] = {t for t in targets if t and t != name}
    return graph


def _deepest(dotted: str, modules: Mapping[str, Path]) -> str:
    """The deepest of our modules that ``dotted`` names ("" when it is none of ours)."""
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in modules:
            return ".".join(parts[:n])
    return ""


# --------------------------------------------------------------------------------------------
# Rust


_RAW_STRING = re.compile(r'b?r(#*)"')
_CHAR = re.compile(r"'(\\(x[0-9a-fA-F]{2}|u\{[0-9a-fA-F]+\}|.)|[^\\'])'")
_WORD = re.compile(r"\w+")


def rust_blank(source: str) -> str:
    """``source`` with comments removed and the insides of string and char literals blanked
    (lifetimes kept), so that only code is left to search."""
    out: list[str] = []
    i, n = 0, len(source)
    while i < n:
        c = source[i]
        if source.startswith("//", i):
            j = source.find("\n", i)
            i = n if j < 0 else j
        elif source.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if source.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif source.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
            out.append(" ")
        elif raw := _RAW_STRING.match(source, i):
            end = source.find('"' + raw.group(1), raw.end())
            out.append('""')
            i = n if end < 0 else end + 1 + len(raw.group(1))
        elif c == '"' or source.startswith('b"', i):
            i = source.find('"', i) + 1
            while i < n and source[i] != '"':
                i += 2 if source[i] == "\\" else 1
            out.append('""')
            i += 1
        elif c == "'" and (char := _CHAR.match(source, i)):
            out.append("' '")
            i = char.end()
        elif word := _WORD.match(source, i):  # whole, so that no literal starts inside a word
            out.append(word.group())
            i = word.end()
        else:
            out.append(c)
            i += 1
    return "".join(out)


_PATH_START = re.compile(r"(?<![\w:$])\$?(crate|super|self)\s*::")
_PATH = re.compile(r"\$?\w+(\s*::\s*\w+)*")
_VISIBILITY = re.compile(r"(?<![\w:])pub\s*\(\s*in\s[^)]*\)")
_USE = re.compile(r"(?<![\w:])use\s+([^;]*);")
_INLINE_MOD = re.compile(r"(?<![\w:])mod\s+(\w+)\s*\{")


def use_paths(tree: str) -> list[list[str]]:
    """The paths of one ``use`` tree (``crate::{a::b, c::{self, d as e}}`` → ``crate::a::b``,
    ``crate::c``, ``crate::c::d``); ``*`` and renames end a path."""
    tokens = [t for t in re.findall(r"::|[{},*]|\w+|\S", tree) if t != "$"]
    paths: list[list[str]] = []

    def parse(position: int, prefix: list[str]) -> int:
        path = list(prefix)
        while position < len(tokens):
            token = tokens[position]
            if token == "{":
                position += 1
                while tokens[position] != "}":
                    position = parse(position, path)
                    if tokens[position] == ",":
                        position += 1
                return position + 1
            if token in (",", "}"):
                break
            if token == "as":
                position += 2
                continue
            if token == "self" and path:
                pass  # `a::{self}` names `a`
            elif token not in ("::", "*"):
                path.append(token)
            position += 1
        if path:
            paths.append(path)
        return position

    parse(0, [])
    return paths


def rust_files(root: Path = RUST) -> dict[tuple[str, ...], Path]:
    """Module path → the file that holds it (``()`` → ``lib.rs``)."""
    modules: dict[tuple[str, ...], Path] = {}
    for path in sorted(root.rglob("*.rs")):
        parts = path.relative_to(root).with_suffix("").parts
        if parts == ("lib",):
            modules[()] = path
        elif parts[-1] == "mod":
            modules[parts[:-1]] = path
        else:
            modules[parts] = path
    return modules


def rust_graph(root: Path = RUST) -> Graph:
    files = rust_files(root)
    graph: Graph = {}
    for module, path in files.items():
        code = _VISIBILITY.sub(lambda m: " " * len(m.group()), rust_blank(path.read_text(encoding="utf-8")))
        inline = []  # (start, end, name) of each `mod name { … }`
        for match in _INLINE_MOD.finditer(code):
            depth, j = 1, match.end()
            while depth and j < len(code):
                depth += {"{": 1, "}": -1}.get(code[j], 0)
                j += 1
            inline.append((match.start(), j, match.group(1)))

        def scope(position: int) -> tuple[str, ...]:
            return module + tuple(name for start, end, name in inline if start < position < end)

        found: list[tuple[int, list[str]]] = []
        for match in _USE.finditer(code):
            found.extend((match.start(), p) for p in use_paths(match.group(1)))
        rest = _USE.sub(lambda m: " " * len(m.group()), code)
        for match in _PATH_START.finditer(rest):
            tail = _PATH.match(rest, match.start())
            assert tail is not None
            found.append((match.start(), re.split(r"\s*::\s*", tail.group().lstrip("$"))))

        name = path.relative_to(root).as_posix()
        graph[name] = set()
        for position, segments in found:
            target = _rust_target(scope(position), segments, files)
            if target is not None and target != path:
                graph[name].add(target.relative_to(root).as_posix())
    return graph


def _rust_target(scope: tuple[str, ...], segments: list[str], files: Mapping[tuple[str, ...], Path]) -> Path | None:
    """The file of the deepest module that ``segments`` names, seen from module ``scope``."""
    head, *rest = segments
    if head == "crate":
        base: tuple[str, ...] = ()
    elif head in ("super", "self"):
        base = scope
        while head in ("super", "self"):
            base = base[:-1] if head == "super" else base
            head, *rest = rest or [""]
        rest = [head, *rest] if head else rest
    else:
        return None
    full = base + tuple(rest)
    for n in range(len(full), -1, -1):
        if full[:n] in files:
            return files[full[:n]]
    return None  # pragma: no cover (the crate root always exists)


# --------------------------------------------------------------------------------------------
# the parsers on small cases


def test_cycles_are_found_and_printed() -> None:
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": {"d"}}) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"a", "b"}, "b": set()}) == []
    assert find_cycles({"a": {"b"}, "b": {"a", "c"}, "c": {"b"}}) == [["a", "b", "a"], ["c", "b", "c"]]


def test_python_graph_follows_every_kind_of_import(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    for name, text in {
        "__init__.py": "from pkg.a import thing\n",
        "a.py": "import os\nthing = 1\ndef f():\n    from . import b\n",
        "b.py": "from .sub import c\nfrom pkg import a as _a\n",
        "sub/__init__.py": "from .. import b\nfrom . import helper_name\n",
        "sub/c.py": "import pkg.sub\nfrom ..a import thing\n",
        "ext.pyi": "",
        "d.py": "from pkg import ext\nimport pkg.sub.c\n",
    }.items():
        (pkg / name).write_text(text)
    assert python_graph(tmp_path, "pkg") == {
        "pkg": {"pkg.a"},
        "pkg.a": {"pkg.b"},
        "pkg.b": {"pkg.sub.c", "pkg.a"},
        "pkg.sub": {"pkg.b"},
        "pkg.sub.c": {"pkg.sub", "pkg.a"},
        "pkg.ext": set(),
        "pkg.d": {"pkg.ext", "pkg.sub.c"},
    }


def test_rust_graph_follows_uses_paths_and_test_modules(tmp_path: Path) -> None:
    (tmp_path / "a" / "b").mkdir(parents=True)
    for name, text in {
        "lib.rs": "pub mod a;\npub mod error;\n",
        "error.rs": "pub struct E;\n",
        "a/mod.rs": "pub mod b;\npub mod c;\npub fn f() {}\nmacro_rules! e { () => { $crate::error::E } }\n",
        "a/b/mod.rs": "pub mod d;\nuse super::{c::{self, G as H}, f};\n// use crate::error::E;\n",
        "a/b/d.rs": 'fn g() { let s = "crate::error::E"; let c = \'"\'; super::super::f(); }\n'
        "#[cfg(test)]\nmod tests {\n    use super::*;\n    use crate::error::{E};\n}\n",
        "a/c.rs": "use crate::a::b::d::Item;\npub(in crate::a) fn h<'a>(x: &'a str) -> &'a str { let _ = self::h; x }\n",
    }.items():
        (tmp_path / name).write_text(text)
    assert rust_graph(tmp_path) == {
        "lib.rs": set(),
        "error.rs": set(),
        "a/mod.rs": {"error.rs"},
        "a/b/mod.rs": {"a/c.rs", "a/mod.rs"},
        "a/b/d.rs": {"a/mod.rs", "error.rs"},
        "a/c.rs": {"a/b/d.rs"},
    }


# --------------------------------------------------------------------------------------------
# the tree


def test_python_modules_import_no_cycle() -> None:
    graph = python_graph()
    assert "embcore.params" in graph and "embcore.control" in graph["embcore"]
    cycles = find_cycles(graph)
    assert not cycles, _report(cycles)


def test_rust_modules_use_no_cycle() -> None:
    graph = rust_graph()
    assert "plant/full/mod.rs" in graph and "params.rs" in graph["plant/full/mod.rs"]
    cycles = find_cycles(graph)
    assert not cycles, _report(cycles)


def test_rust_crate_root_holds_only_lib_error_params() -> None:
    assert sorted(p.name for p in RUST.glob("*.rs")) == ["error.rs", "lib.rs", "params.rs"]
