"""A web twin's bounds on the command line: checked before any frame is sampled, refused in one
line naming the value and the limit, the previous twin kept; and the size bound's count against
the .glb a twin holds."""

import base64
import gzip
import re
import subprocess
import sys
from pathlib import Path

import bpy
import pytest

from qd_addon.exports import web_twin
from qd_addon.pipeline import render as render_movie

REPO = Path(__file__).resolve().parents[2]

TINY = ["--resolution", "64x36"]
PROGRAM = "i j k"


def run(*arguments):
    return render_movie.main([*TINY, *map(str, arguments)])


@pytest.fixture(scope="module")
def twin(tmp_path_factory):
    """The twin of PROGRAM within the real bounds, read back: its path and bytes, the belt's kept
    frames, the size of its .glb and the size bound's count for its scene and kept frames."""
    out = tmp_path_factory.mktemp("twin") / "lesson.html"
    assert run("--program", PROGRAM, "--out", out) == 0
    html = out.read_text(encoding="utf-8")
    state = web_twin.read_page(html)[2]
    glb = gzip.decompress(base64.b64decode(re.search(r'id="qd-glb">([^<]*)<', html).group(1)))
    kept = {
        name: sorted(
            {frame for copy, frames in state["keyframes"].items() if state["nodes"][copy] == name for frame in frames}
        )
        for name in {state["nodes"][copy] for copy in state["morphing"]}
    }
    scene = bpy.context.scene
    frames = range(scene.frame_start, scene.frame_end + 1)
    counted = web_twin.glb_bytes_at_least(
        web_twin._exported_meshes(scene), frames, {name: (None, keep) for name, keep in kept.items()}
    )
    return out, out.read_bytes(), kept["QD Belt"], len(glb), counted


def refused(capsys, out, previous):
    """The refusal's one line, once it is checked that no frame was sampled and nothing written."""
    captured = capsys.readouterr()
    assert "baking the web twin" not in captured.out  # the first frame sampled prints it
    assert out.read_bytes() == previous
    assert sorted(p.name for p in out.parent.iterdir()) == ["captions", "lesson.html"]
    assert [p.name for p in (out.parent / "captions").iterdir()] == ["lesson.vtt"]
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    return lines[0]


def test_a_twin_past_the_morph_target_bound_is_refused_before_any_frame_naming_the_count(twin, capsys, monkeypatch):
    out, previous, kept, _, _ = twin
    capsys.readouterr()
    monkeypatch.setattr(web_twin, "MAX_CHUNKS", 1)
    monkeypatch.setattr(web_twin, "MAX_TARGETS", len(kept) - 1)
    assert run("--program", PROGRAM, "--out", out) == 2
    line = refused(capsys, out, previous)
    past = f"more than {len(kept) - 1} morph targets to stay within 0.9 px by frame {kept[-1]} of"
    assert f"QD Belt needs {past}" in line and f"a web twin has at most {len(kept) - 1} " in line


def test_a_twin_past_the_size_bound_is_refused_before_any_frame_naming_the_size(twin, capsys, monkeypatch):
    out, previous, _, _, counted = twin
    capsys.readouterr()
    monkeypatch.setattr(web_twin, "MAX_GLB_BYTES", counted - 1)
    assert run("--program", PROGRAM, "--out", out) == 2
    line = refused(capsys, out, previous)
    megabytes = f"{counted / 2**20:,.1f} MB, more than the {(counted - 1) / 2**20:,.1f} MB"
    assert f"glTF would hold at least {megabytes} a browser can read from one page" in line


def test_the_size_bound_counts_most_of_what_a_twin_holds_and_never_more(twin):
    """The count, from the meshes and the kept frames alone, is a lower bound of the .glb written,
    and most of it (the morph targets' weights and vertices dominate)."""
    _, _, _, glb_bytes, counted = twin
    assert 0.5 * glb_bytes <= counted <= glb_bytes


def test_the_twins_phases_show_in_order_and_its_sampling_is_timed_from_its_first_frame(tmp_path):
    """In a process of its own, its output a pipe: what a log shows while Blender's lines are hidden."""
    script = REPO / "scripts" / "render_movie.py"
    arguments = ["--resolution", "64x36", "--program", "i j", "--out", str(tmp_path / "t.html")]
    result = subprocess.run([sys.executable, str(script), *arguments], capture_output=True, text=True, check=True)
    lines = result.stdout.splitlines()
    phases = [line.split(" frame ")[0] for line in lines[:-1]]
    firsts = sorted(set(phases), key=phases.index)
    assert firsts[-3:] == ["checking the web twin's bounds", "baking the web twin:", "exporting the web twin"]
    first_sampled = next(line for line in lines if line.startswith("baking the web twin: frame 1 of "))
    assert " 0:00 elapsed " in first_sampled
