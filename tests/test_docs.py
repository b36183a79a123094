"""The project's files point only inside the repository.

Every citation of ``docs/conventions.md §N`` names a section that exists, every relative
Markdown link resolves to a file of the repository, and no file cites a document the
repository does not hold (the notes it grew from). Reference: the files themselves.
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONVENTIONS = ROOT / "docs" / "conventions.md"


def _project_files():
    for sub in ("src", "tests", "benchmarks", "docs"):
        for path in sorted((ROOT / sub).rglob("*")):
            if path.suffix in (".py", ".md", ".toml") and "__pycache__" not in path.parts:
                yield path
    yield ROOT / "README.md"
    yield ROOT / "pyproject.toml"
    yield ROOT / "Makefile"


def _sections() -> set[str]:
    """Numbers of the sections of docs/conventions.md ("7", "9.1", ...)."""
    return set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)[. ]", CONVENTIONS.read_text(), re.M))


def test_conventions_sections_exist():
    assert {"1", "2", "3", "4", "5", "6", "7", "8", "9", "9.1", "9.2", "9.3"} <= _sections()


def test_every_conventions_citation_names_a_section():
    sections = _sections()
    cited = 0
    for path in _project_files():
        text = path.read_text()
        for m in re.finditer(r"conventions(?:\.md)?`{0,2}\)? §(\d+(?:\.\d+)?)(?:-(\d+))?", text):
            cited += 1
            for number in filter(None, m.groups()):
                assert number in sections, (path.relative_to(ROOT), m.group(0))
    assert cited >= 10  # docstrings, tests and docs cite it


# assembled so that this file does not match itself
_OUTSIDE = ["DESIGN" + ".md", "PERFORMANCE" + ".md", "../" + "shared", "design" + " notes"]


@pytest.mark.parametrize("needle", _OUTSIDE)
def test_no_file_points_outside_the_repository(needle):
    hits = [str(p.relative_to(ROOT)) for p in _project_files() if needle in p.read_text()]
    assert not hits, hits


def test_relative_markdown_links_resolve():
    for path in [*(ROOT / "docs").glob("*.md"), ROOT / "README.md"]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", path.read_text()):
            if "://" in target:
                continue
            assert (path.parent / target).exists(), (path.relative_to(ROOT), target)


def test_no_file_names_a_workload_by_a_tracker_number():
    """Workloads and cases are named by what they are, not by a ticket outside the repo."""
    pattern = re.compile(r"\bissue[- ]#?\d", re.IGNORECASE)
    hits = [str(p.relative_to(ROOT)) for p in _project_files() if pattern.search(p.read_text())]
    assert not hits, hits
