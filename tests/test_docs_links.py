"""The docs hold together: every relative link and anchor in README.md, CHANGELOG.md and
docs/ resolves, the README stays a front page, and the pages speak of the project, not of
the work sessions that built it (history lives in CHANGELOG.md, with dates and commits)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README_MAX_LINES = 150

#: Words that number the project's work history instead of dating it (a work session or an
#: issue followed by its number, "this session"; the samples are in the test below). "A training
#: session" (a resumable run's part) and names like ``logs/session_000`` are not history.
HISTORY_WORDS = re.compile(r"\b(?:sessions?[ -]?\d|issues?[ -]?#?\d|this session\b)",
                           re.IGNORECASE)

LINK = re.compile(r"!?\[(?P<text>[^\]]*)\]\((?P<target>[^)\s]+)\)")
FENCE = re.compile(r"^(```|~~~)")
INLINE_CODE = re.compile(r"`[^`]*`")
HEADING = re.compile(r"^(#{1,6})\s+(?P<title>.+?)\s*#*\s*$")


def doc_pages() -> list[Path]:
    return [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").rglob("*.md"))]


def prose_lines(text: str) -> list[tuple[int, str]]:
    """(line number, line) outside fenced code blocks."""
    lines, fenced = [], False
    for number, line in enumerate(text.splitlines(), 1):
        if FENCE.match(line.lstrip()):
            fenced = not fenced
            continue
        if not fenced:
            lines.append((number, line))
    return lines


def github_slug(title: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation other than ``-`` and ``_``
    dropped (inline-code backticks and link syntax included), spaces turned into ``-``."""
    title = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", title)  # a link keeps its text
    title = title.strip().lower()
    title = re.sub(r"[^\w\- ]", "", title)
    return title.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """Every heading anchor of ``page``, with GitHub's -1, -2 ... for repeated titles."""
    seen: dict[str, int] = {}
    found = set()
    for _, line in prose_lines(page.read_text()):
        match = HEADING.match(line)
        if not match:
            continue
        slug = github_slug(match["title"])
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        found.add(slug if count == 0 else f"{slug}-{count}")
    return found


def links(page: Path) -> list[tuple[int, str]]:
    """(line number, target) of every relative link and image in ``page``'s prose."""
    found = []
    for number, line in prose_lines(page.read_text()):
        for match in LINK.finditer(INLINE_CODE.sub("", line)):
            target = match["target"]
            if not re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto: ...
                found.append((number, target))
    return found


def broken_links(page: Path, root: Path = ROOT) -> list[str]:
    """One line per link of ``page`` whose file or heading does not exist."""
    problems = []
    for number, target in links(page):
        path_part, _, anchor = target.partition("#")
        resolved = (page.parent / path_part).resolve() if path_part else page
        where = f"{page.relative_to(root)}:{number}: {target}"
        if not resolved.exists():
            problems.append(f"{where} (no such file)")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            problems.append(f"{where} (no heading with that anchor)")
    return problems


@pytest.mark.parametrize("page", doc_pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_and_anchor_resolves(page):
    assert page.exists()
    assert broken_links(page) == []


@pytest.mark.parametrize("page", doc_pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_page_numbers_its_history(page):
    hits = [f"{page.relative_to(ROOT)}:{number}: {line.strip()}"
            for number, line in enumerate(page.read_text().splitlines(), 1)
            if HISTORY_WORDS.search(line)]
    assert hits == []


def test_readme_is_a_front_page():
    assert len((ROOT / "README.md").read_text().splitlines()) <= README_MAX_LINES


def test_every_docs_page_is_in_the_index():
    index = ROOT / "docs" / "README.md"
    listed = {(index.parent / target.partition("#")[0]).resolve() for _, target in links(index)}
    pages = {page.resolve() for page in (ROOT / "docs").glob("*.md") if page != index}
    assert sorted(str(p.relative_to(ROOT)) for p in pages - listed) == []


def test_history_words_pattern():
    # the numbered samples are built from parts, so that this file does not read as history
    numbers = {"s": "Session", "i": "Issue"}
    for numbered in (f"{numbers['s']} 8's change", f"in {numbers['s'].lower()}s 3-5",
                     f"the {numbers['s'].lower()}-7 host", f"{numbers['s'].lower()}8.log",
                     f"{numbers['i'].lower()} 11 asks", f"{numbers['i']} #9",
                     "measured in this session"):
        assert HISTORY_WORDS.search(numbered), numbered
    for legit in ("a training session", "logs/session_000/", "sessions[-1].interrupted",
                  "the issue tracker", "issued 5 commands", "wall-clock per session"):
        assert not HISTORY_WORDS.search(legit), legit


def test_slugs_and_link_checks_can_fail(tmp_path):
    assert github_slug("Demonstrations as a Minari dataset (`python -m eval.collect`)") == (
        "demonstrations-as-a-minari-dataset-python--m-evalcollect")
    assert github_slug("Where the time goes") == "where-the-time-goes"
    page = tmp_path / "page.md"
    page.write_text("# Title\n## Title\n[ok](#title-1) [bad](#nowhere) [gone](missing.md)\n"
                    "```\n[inside a code block](ignored.md)\n```\n[web](https://example.org)\n")
    assert broken_links(page, root=tmp_path) == [
        "page.md:3: #nowhere (no heading with that anchor)",
        "page.md:3: missing.md (no such file)"]
