"""The documentation holds together: the README stays a front door, every relative link and image
points at a file (and heading) that exists, and the layout in CONTRIBUTING.md names real paths and
every module of the add-on and the pipeline. Plain Python: no bpy."""

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README_MAX_LINES = 200
PAGES = sorted([REPO / "README.md", REPO / "CONTRIBUTING.md", *(REPO / "docs").glob("*.md")])
FENCE = re.compile(r"^```.*?^```", re.DOTALL | re.MULTILINE)
INLINE_CODE = re.compile(r"`[^`\n]*`")
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*\s*$", re.MULTILINE)


def prose(text):
    """Markdown without its code: fenced blocks and inline code hold no links."""
    return INLINE_CODE.sub("", FENCE.sub("", text))


def links(text):
    """The targets of the links and images in ``text``."""
    return LINK.findall(prose(text))


def anchor(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[`*_]|\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path):
    return {anchor(heading) for heading in HEADING.findall(FENCE.sub("", path.read_text(encoding="utf-8")))}


def broken_links(page):
    """The relative links of ``page`` whose file, or heading, does not exist."""
    broken = []
    for target in links(page.read_text(encoding="utf-8")):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:: not this repository's
            continue
        name, _, fragment = target.partition("#")
        path = (page.parent / name).resolve() if name else page
        if not path.exists():
            broken.append(target)
        elif fragment and path.suffix == ".md" and fragment not in anchors(path):
            broken.append(target)
    return broken


def layout_paths(text):
    """The paths of the first ```text block under "## Layout": each line starts with a name, a
    child indented two spaces under its folder (folders end in /)."""
    section = text.split("\n## Layout", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"^```text\n(.*?)^```", section, re.DOTALL | re.MULTILINE).group(1)
    folders, paths = [], []
    for line in block.splitlines():
        if not line.strip():
            continue
        depth = (len(line) - len(line.lstrip(" "))) // 2
        name = line.split()[0]
        del folders[depth:]
        paths.append("".join(folders) + name)
        if name.endswith("/"):
            folders.append(name)
    return paths


def exists(path, folder):
    return path.is_dir() if folder else path.is_file()


def test_the_readme_is_a_front_door():
    lines = (REPO / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(REPO)))
def test_every_relative_link_and_image_exists(page):
    assert broken_links(page) == []


def test_every_docs_page_is_linked_from_the_readme():
    linked = {(REPO / target.partition("#")[0]).resolve() for target in links((REPO / "README.md").read_text())}
    assert [page.name for page in (REPO / "docs").glob("*.md") if page.resolve() not in linked] == []


def test_a_broken_link_or_heading_is_found(tmp_path):
    (tmp_path / "there.md").write_text("# A heading, with `code`\n")
    page = tmp_path / "page.md"
    page.write_text(
        "[ok](there.md) [ok](there.md#a-heading-with-code) ![gone](gone.png) [gone](there.md#nowhere)\n"
        "`[not a link](nowhere.md)` [web](https://example.org/x)\n```\n[code](nowhere.md)\n```\n"
    )
    assert broken_links(page) == ["gone.png", "there.md#nowhere"]


def test_every_path_of_the_layout_exists():
    paths = layout_paths((REPO / "CONTRIBUTING.md").read_text(encoding="utf-8"))
    assert len(paths) > 50
    missing = [path for path in paths if not exists(REPO / path, folder=path.endswith("/"))]
    assert missing == []


def test_the_layout_names_every_module_of_the_add_on_and_the_pipeline():
    named = set(layout_paths((REPO / "CONTRIBUTING.md").read_text(encoding="utf-8")))
    modules = [*(REPO / "qd_addon").rglob("*.py"), *(REPO / "scripts").rglob("*.py")]
    unnamed = [
        path.relative_to(REPO).as_posix()  # the layout's names, written with '/' on every system
        for path in modules
        if path.name != "__init__.py" and "__pycache__" not in path.parts
    ]
    unnamed = [path for path in unnamed if path not in named]
    assert sorted(unnamed) == []


def test_the_fonts_are_the_sizes_the_readme_states():
    """The README's "which keeps them at 20 and 11 KB": DejaVuSans.ttf and DejaVuSans-Bold.ttf."""
    stated = re.search(r"keeps them at (\d+) and (\d+) KB", " ".join((REPO / "README.md").read_text().split()))
    fonts = [REPO / "assets" / "fonts" / name for name in ("DejaVuSans.ttf", "DejaVuSans-Bold.ttf")]
    assert stated and [round(font.stat().st_size / 1024) for font in fonts] == [int(n) for n in stated.groups()]
