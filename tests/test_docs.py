"""The documentation in ``docs/``: it builds with warnings as errors, every public name it
renders has a docstring, the how-to guides' code blocks run, the code's citations of it resolve,
and no tracked file refers to a path outside the repository."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: Pages whose ``python`` and ``bash`` blocks are run, in order, one namespace per page.
RUN_PAGES = sorted((DOCS / "how-to").glob("*.md"))
#: Languages of blocks that run; other blocks (toml, text, console output) are data.
RUN_LANGUAGES = {"python", "bash"}
#: A citation of the documentation from the code: ``docs/<page>.md`` with an optional anchor.
CITATION = re.compile(r"docs/((?:[\w.-]+/)*[\w.-]+\.md)(#[\w-]+)?")
#: Files outside the repository that earlier versions cited, and absolute paths of one machine.
OUTSIDE = re.compile(r"\.\./shared|\bSPEC\.md\b|\bARCHITECTURE\.md\b|\bSPEC §|(?<![\w.])/(?:work|root|home)/")


def tracked_text_files() -> list[Path]:
    """The repository's tracked files that are text (as git sees them)."""
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    files = []
    for name in out.decode().split("\0"):
        path = ROOT / name
        if not name or not path.is_file():
            continue
        head = path.read_bytes()[:8192]
        if b"\0" not in head:
            files.append(path)
    return files


class _Ids(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for key, value in attrs:
            if key == "id" and value:
                self.ids.add(value)


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The documentation built by ``mkdocs build --strict`` (warnings are errors)."""
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def test_docs_build_without_warnings(site: Path) -> None:
    assert (site / "index.html").is_file()
    assert (site / "api" / "embcore.html").is_file()


def test_every_public_name_in_the_api_reference_has_a_docstring() -> None:
    import griffe

    package = griffe.load("embcore", search_paths=[str(ROOT / "python")], allow_inspection=False)
    rendered = re.findall(r"^::: ([\w.]+)", "\n".join(p.read_text() for p in (DOCS / "api").glob("*.md")), re.M)
    assert rendered, "docs/api renders no module"
    missing: list[str] = []

    def walk(obj: Any) -> None:
        for name, member in obj.members.items():
            if name.startswith("_") or not member.is_public or member.is_module:
                continue
            target = member.final_target if member.is_alias else member
            if target.is_attribute:
                continue
            if not target.docstring:
                missing.append(f"{obj.path}.{name}")
            if target.is_class:
                walk(target)

    for path in rendered:
        module = package
        for part in path.split(".")[1:]:
            module = module.members[part]
        if not module.docstring:
            missing.append(path)
        walk(module)
    assert not missing, "public names without a docstring: " + ", ".join(sorted(set(missing)))


def test_citations_of_the_docs_resolve(site: Path) -> None:
    ids: dict[str, set[str]] = {}
    broken = []
    for path in tracked_text_files():
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            for page, anchor in CITATION.findall(line):
                html = site / Path(page).with_suffix(".html")
                where = f"{path.relative_to(ROOT)}:{number}: docs/{page}{anchor}"
                if not (DOCS / page).is_file():
                    broken.append(where + " (no such page)")
                    continue
                if anchor:
                    if page not in ids:
                        parser = _Ids()
                        parser.feed(html.read_text(encoding="utf-8"))
                        ids[page] = parser.ids
                    if anchor[1:] not in ids[page]:
                        broken.append(where + " (no such section)")
    assert not broken, "\n".join(broken)


def test_no_tracked_file_refers_outside_the_repository() -> None:
    found = []
    link = re.compile(r"\]\(([^)#\s]+)")
    for path in tracked_text_files():
        if path == Path(__file__).resolve():
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        for number, line in enumerate(text.splitlines(), 1):
            if OUTSIDE.search(line):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()[:100]}")
            if path.suffix == ".md":
                for target in link.findall(line):
                    if "://" in target or target.startswith("mailto:"):
                        continue
                    resolved = (path.parent / target).resolve()
                    if ROOT not in resolved.parents and resolved != ROOT:
                        found.append(f"{path.relative_to(ROOT)}:{number}: link to {target}")
    assert not found, "\n".join(found)


def code_blocks(page: Path) -> list[tuple[str, str, int]]:
    """(language, source, line) of every fenced block of ``page``, in order."""
    from markdown_it import MarkdownIt

    tokens = MarkdownIt("commonmark").parse(page.read_text(encoding="utf-8"))
    return [(t.info.split()[0] if t.info else "", t.content, (t.map or [0])[0] + 1) for t in tokens if t.type == "fence"]


def test_how_to_guides_exist() -> None:
    assert len(RUN_PAGES) >= 8, [p.name for p in RUN_PAGES]
    for page in RUN_PAGES:
        assert any(lang in RUN_LANGUAGES for lang, _, _ in code_blocks(page)), f"{page.name} runs no code"


@pytest.mark.parametrize("page", RUN_PAGES, ids=[p.stem for p in RUN_PAGES])
def test_how_to_code_blocks_run(page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each page's blocks run in order in a fresh working directory that holds the repository's
    ``scenarios/`` and an empty ``logs/``: python blocks in one namespace, bash blocks by
    ``bash -euo pipefail`` with this interpreter's ``embcore`` first on the PATH."""
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    (tmp_path / "logs").mkdir()
    monkeypatch.chdir(tmp_path)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}", "MPLBACKEND": "Agg"}
    namespace: dict[str, Any] = {"__name__": "__main__"}
    for language, source, line in code_blocks(page):
        if language == "python":
            try:
                exec(compile(source, f"{page.name}:{line}", "exec"), namespace)
            except Exception as error:
                raise AssertionError(f"{page.name}, block at line {line} failed: {error!r}") from error
        elif language == "bash":
            result = subprocess.run(["bash", "-euo", "pipefail", "-c", source], env=env, capture_output=True, text=True)
            assert result.returncode == 0, f"{page.name}, block at line {line}:\n{source}\n{result.stdout}\n{result.stderr}"
