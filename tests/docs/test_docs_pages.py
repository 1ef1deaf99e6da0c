"""Every code block of the documentation site's pages and of the README runs as printed (support.code_blocks), and every page is in the site.

The README's two job commands (the main job, and the tests, which CI runs itself from ``.ci/run``) are checked to
be there exactly as printed, not run.
"""

from __future__ import annotations

import pytest

from support import ROOT
from support.code_blocks import LANGUAGES, blocks, run_block

DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md"))
README = ROOT / "README.md"
#: The README's two commands: the main job (about 4 minutes) and the tests (CI runs exactly this); not run here.
JOBS = ('python3 -m pip install ".[urdf,mujoco,tune]" && rovo run all --out runs/thesis\n',
        'python3 -m pip install -e ".[dev]" && python3 -m pytest\n')


@pytest.fixture
def registry_kept():
    """A page may register an estimator (docs/estimators.md does): the registry is put back as it was."""
    from rovo.observers import REGISTRY

    kept = dict(REGISTRY)
    yield
    REGISTRY.clear()
    REGISTRY.update(kept)


def test_every_page_is_in_the_sites_navigation():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    assert PAGES and all(f" {page.name}" in nav for page in PAGES), [p.name for p in PAGES if f" {p.name}" not in nav]


def test_the_pages_hold_only_blocks_that_run_or_are_shown():
    found = [(page.name, b.line, b.language) for page in PAGES for b in blocks(page.read_text(encoding="utf-8"))]
    assert sum(language != "text" for _, _, language in found) >= 8
    assert [f for f in found if f[2] not in LANGUAGES] == []


@pytest.mark.slow  # the pages' commands start rovo (the getting-started page: about 15 s)
@pytest.mark.parametrize("page", [p for p in PAGES if any(b.language != "text" for b in blocks(p.read_text(encoding="utf-8")))],
                         ids=lambda p: p.stem)
def test_the_code_blocks_of_a_page_run_as_printed(page, tmp_path, registry_kept):
    pytest.importorskip("rosbags")
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    for block in blocks(page.read_text(encoding="utf-8")):
        run_block(block, page, tmp_path)


def test_the_readme_is_a_front_page_with_the_two_commands_as_printed():
    text = README.read_text(encoding="utf-8")
    codes = [b.code for b in blocks(text)]
    assert [job for job in JOBS if job not in codes] == []
    assert len(text.splitlines()) <= 250
    assert [(b.line, b.language) for b in blocks(text) if b.language not in LANGUAGES] == []


@pytest.mark.slow  # the five-command recipe starts rovo (about 15 s)
def test_the_code_blocks_of_the_readme_run_as_printed(tmp_path, registry_kept):
    pytest.importorskip("rosbags")
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    run = [b for b in blocks(README.read_text(encoding="utf-8")) if b.code not in JOBS]
    assert sum(b.language != "text" for b in run) >= 1
    for block in run:
        run_block(block, README, tmp_path)


def test_the_readmes_picture_is_in_the_repository_and_small():
    import re

    text = README.read_text(encoding="utf-8")
    pictures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert pictures, "no picture in the README"
    for picture in pictures:
        path = ROOT / picture
        assert path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", picture
        assert path.stat().st_size < 150_000, (picture, path.stat().st_size)


def test_a_failing_block_is_reported_with_its_page_and_line(tmp_path):
    from support.code_blocks import Block

    with pytest.raises(AssertionError, match=r"page.md, line 7: exit code 3"):
        run_block(Block("bash", "exit 3\n", 7), DOCS / "page.md", tmp_path)
    with pytest.raises(AssertionError, match="page.md, line 2"):
        run_block(Block("python", ">>> 1 + 1\n3\n", 2), DOCS / "page.md", tmp_path)
