"""The extension through Blender's own command line: validated, built as one zip a platform,
each zip validated, this machine's installed from the zip into a fresh user folder and enabled in
a new session with its operators and assets; a web twin exported there, and lessons rendered
there (``blender --command qd render``, Render Lesson in the background, a farm bundle) with
nothing of the repository at hand, no network, no ffmpeg but the bundled one and no speech engine
but the bundled one (the chroot has no libespeak-ng): voiced movies whose decoded sound speaks
inside every cue."""

import base64
import gzip
import hashlib
import json
import re
import shlex
import subprocess
import sys
import zipfile
from html.parser import HTMLParser
from pathlib import Path

import yaml

from qd_addon.exports import web_twin
from scripts.build_extension import fetch_wheels
from tests.blender_binary.conftest import MANIFEST, REPO, result_of
from tests.movie_colours import chapter_titles
from tests.speech import AAC_MARGIN, check_speech_and_silence, sound_track

PLATFORMS = {platform.replace("-", "_") for platform in MANIFEST["platforms"]}
ZIPS = sorted(f"{MANIFEST['id']}-{MANIFEST['version']}-{platform}.zip" for platform in PLATFORMS)

# Run in a new Blender session after the install: what the enabled extension offers.
USE_INSTALLED = r"""
import json, sys
import bpy
module = "bl_ext.user_default.quaternion_demonstrator"
result = {"enabled": module in bpy.context.preferences.addons,
          "assets": sys.modules[module + ".qd_addon.blender.assets"].path("fonts/DejaVuSansMono.woff2"),
          "add": list(bpy.ops.qd.add_demonstrator()),
          "multiply": list(bpy.ops.qd.multiply(axis="j"))}
result["q"] = list(bpy.context.active_object.qd.q)
print("RESULT " + json.dumps(result))
"""


def test_validate_build_install_and_use(chroot, tmp_path):
    fetch_wheels()
    validated = chroot.blender("--command", "extension", "validate", REPO)
    assert "Success" in validated.stdout, validated.stdout
    zips, user = chroot.build_and_install(tmp_path)
    assert [path.name for path in zips] == ZIPS
    wheels = {Path(wheel).name for wheel in MANIFEST["wheels"]}
    for path in zips:
        validated = chroot.blender("--command", "extension", "validate", path)
        assert "Success" in validated.stdout, validated.stdout
        names = zipfile.ZipFile(path).namelist()
        assert "assets/fonts/DejaVuSansMono.woff2" in names
        bundled = sorted(Path(name).name.split("-")[0] for name in names if name.startswith("wheels/"))
        assert bundled == ["imageio_ffmpeg", "qd_espeak_ng"]  # its platform's ffmpeg and voice, no other
        assert {Path(name).name for name in names if name.startswith("wheels/")} <= wheels
    package = user / "extensions" / "user_default" / "quaternion_demonstrator"
    assert (package / "blender_manifest.toml").is_file()

    session = chroot.blender("-b", "--python-expr", USE_INSTALLED, user=user)
    result = result_of(session.stdout)
    assert result["enabled"]
    assert result["assets"] == str(package / "assets" / "fonts" / "DejaVuSansMono.woff2")
    assert result["add"] == result["multiply"] == ["FINISHED"]
    assert [round(c, 6) for c in result["q"]] == [0, 0, 1, 0]  # 1 j = j
    assert "Traceback" not in session.stdout, session.stdout


def test_build_extension_script_takes_its_arguments_after_the_double_dash(chroot, tmp_path):
    fetch_wheels()  # on the host: the chroot's Python has no pip
    built = chroot.blender("-b", "-P", "scripts/build_extension.py", "--", "--output-dir", tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ZIPS, built.stdout


# Run from a folder outside the repository, after the install: a short program keyed and
# exported through the installed extension's own operator.
EXPORT_INSTALLED = r"""
import json, os, sys
import bpy
repo, out = sys.argv[sys.argv.index("--") + 1 :]
module = "bl_ext.user_default.quaternion_demonstrator"
result = {"cwd": os.getcwd(),
          "repo_on_path": [p for p in sys.path if os.path.realpath(p or os.getcwd()) == repo],
          "add": list(bpy.ops.qd.add_demonstrator()),
          "program": list(bpy.ops.qd.run_program(program="i j"))}
scene = bpy.context.scene
camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
scene.collection.objects.link(camera)
camera.location, camera.rotation_euler = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0)
scene.camera = camera
result["frames"] = scene.frame_end - scene.frame_start + 1
result["export"] = list(bpy.ops.qd.export_web_twin(filepath=out))
result["exporter"] = sys.modules[module + ".qd_addon.exports.web_twin"].__file__
result["loaded"] = sorted({m.__file__ for m in list(sys.modules.values())
                           if (getattr(m, "__file__", None) or "").startswith(repo + os.sep)})
print("RESULT " + json.dumps(result))
"""


class Elements(HTMLParser):
    """The start tags of a page and the text of each <script> by its type."""

    def __init__(self):
        super().__init__()
        self.tags, self.scripts, self._script = [], {}, None

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._script = dict(attrs).get("type") if tag == "script" else None

    def handle_data(self, data):
        if self._script is not None:
            self.scripts[self._script] = self.scripts.get(self._script, "") + data


def test_the_installed_zip_exports_a_web_twin_on_its_own(chroot, tmp_path):
    _, user = chroot.build_and_install(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = elsewhere / "twin.html"
    session = chroot.blender(
        "-b",
        "--python-expr",
        EXPORT_INSTALLED,
        "--",
        REPO,
        out,
        user=user,
        cwd=elsewhere,
        env={"HOME": str(tmp_path / "home")},
    )
    result = result_of(session.stdout)
    package = user / "extensions" / "user_default" / "quaternion_demonstrator"
    assert result["cwd"] == str(elsewhere) and result["repo_on_path"] == [] and result["loaded"] == []
    assert result["exporter"] == str(package / "qd_addon" / "exports" / "web_twin.py")
    assert result["add"] == result["program"] == result["export"] == ["FINISHED"]
    assert sorted(p.name for p in elsewhere.iterdir()) == ["captions", "twin.html"]
    assert [p.name for p in (elsewhere / "captions").iterdir()] == ["twin.vtt"]

    html = out.read_text(encoding="utf-8")
    page = Elements()
    page.feed(html)
    page.close()
    assert html.startswith("<!DOCTYPE html>") and {"html", "head", "body", "script", "canvas"} <= set(page.tags)
    three = json.loads(page.scripts["importmap"])["imports"]["three"]
    module = base64.b64decode(three.removeprefix("data:text/javascript;base64,"))
    assert hashlib.sha256(module).hexdigest() == web_twin.THREE_MODULES["three"][1]  # the pinned release
    glb = gzip.decompress(base64.b64decode(re.search(r'id="qd-glb">(.*?)</script>', html, re.S).group(1)))
    assert glb[:4] == b"glTF" and int.from_bytes(glb[8:12], "little") == len(glb)
    document = json.loads(glb[20 : 20 + int.from_bytes(glb[12:16], "little")])
    assert document["asset"]["version"] == "2.0" and document["meshes"] and document["animations"]
    state = json.loads(page.scripts["application/json"])
    assert state["frame_end"] - state["frame_start"] + 1 == result["frames"] > 1


def cues(path):
    """(start, end, text) of each cue of a WebVTT or SRT file, read with a pattern of its own."""
    stamp = r"(\d\d):(\d\d):(\d\d)[.,](\d\d\d)"
    found = re.findall(rf"{stamp} --> {stamp}\n(.+)", path.read_text(encoding="utf-8"))
    seconds = [
        (
            3600 * int(h) + 60 * int(m) + int(s) + int(ms) / 1000,
            3600 * int(h2) + 60 * int(m2) + int(s2) + int(ms2) / 1000,
            text,
        )
        for h, m, s, ms, h2, m2, s2, ms2, text in found
    ]
    return seconds


def chapters_of(chroot, movie):
    """(start seconds, title) of each chapter mark, as ffprobe reads them."""
    out = chroot.run("ffprobe", "-v", "error", "-show_chapters", "-of", "json", movie).stdout
    return [(float(c["start_time"]), c["tags"]["title"]) for c in json.loads(out)["chapters"]]


def check_lesson(chroot, movie, size, fps):
    """A movie of ``size`` decoded whole, with chapter marks where its steps begin, and its WebVTT
    and SRT subtitles beside it, the same cues, the last ending with the movie."""
    frames, width, height = chroot.probe(movie)
    assert (width, height) == size and frames > fps
    subtitles = movie.parent / "captions" / movie.stem  # where no player loads them by itself
    vtt, srt = cues(subtitles.with_suffix(".vtt")), cues(subtitles.with_suffix(".srt"))
    assert vtt == srt and len(vtt) >= 3
    assert subtitles.with_suffix(".vtt").read_text(encoding="utf-8").startswith("WEBVTT\n")
    assert abs(vtt[-1][1] - frames / fps) < 1 / fps
    marks = chapters_of(chroot, movie)
    assert len(marks) >= 2 and [title for _, title in marks] == chapter_titles(movie)
    # each mark where a step begins (a cue begins), titled by the state the step reaches (a cue's text)
    assert all(any(abs(start - cue[0]) < 1e-3 for cue in vtt) for start, _ in marks), (marks, vtt)
    assert {title for _, title in marks} <= {cue[2] for cue in vtt}, (marks, vtt)
    return vtt, marks


# Run from a folder outside the repository, alone (no ffmpeg, no network), after the install.
RENDER_LESSON = r"""
import json, sys
import bpy
out = sys.argv[sys.argv.index("--") + 1]
result = {"render": list(bpy.ops.qd.render_lesson(program="k k", filepath=out, resolution_x=160, resolution_y=90, fps=8))}
result["voiced"] = list(bpy.ops.qd.render_lesson(program="i j", filepath=out.replace("y.mp4", "w.mp4"), voice=True,
                                                 resolution_x=64, resolution_y=36, fps=4))
try:
    bpy.ops.qd.render_lesson(program="k q", filepath=out.replace(".mp4", "-bad.mp4"))
except RuntimeError as error:
    result["bad"] = str(error)
result["objects"] = sorted(o.name for o in bpy.data.objects)
print("RESULT " + json.dumps(result))
"""


def check_voice(movie, narration):
    """The movie's sound, decoded: speech inside every cue of ``narration``, silence between."""
    times = [(round(start * 1000), round(end * 1000)) for start, end, _ in cues(narration)]
    assert len(times) == 2
    check_speech_and_silence(sound_track(movie), times, margin=AAC_MARGIN)


def test_the_installed_extension_renders_lessons_alone(chroot, tmp_path):
    """`blender --command qd render --program "i j" --out x.mp4` and Render Lesson in the
    background, from the installed zip alone: no repository, no network, no ffmpeg to run but the
    one in the extension's wheel (chapter marks: Blender's own writer adds none), no speech engine
    but the one in its other wheel; the voice spoken there too (nothing on PATH: no Python program
    either, so Blender runs the speech itself)."""
    _, user = chroot.build_and_install(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert chroot.run("/usr/bin/ffmpeg", "-version", alone=True, check=False).returncode != 0  # none to run
    reach = "import socket; socket.create_connection(('deb.debian.org', 80), timeout=10)"
    assert chroot.run("/usr/bin/python3", "-c", reach, alone=True, check=False).returncode != 0  # no network
    system_engine = "import ctypes.util; print(ctypes.util.find_library('espeak-ng'))"
    assert chroot.run("/usr/bin/python3", "-c", system_engine).stdout.strip() == "None"  # the bundle's or none
    alone = {"user": user, "cwd": elsewhere, "alone": True, "env": {"HOME": str(tmp_path / "home")}}
    typed = chroot.blender("--command", "qd", "render", "--program", "i j", "--out", "x.mp4", **alone)
    assert re.search(
        r"^wrote the movie x\.mp4 \(\d+ frames\) with its captions captions/x\.vtt and captions/x\.srt",
        typed.stdout,
        re.M,
    )
    vtt, marks = check_lesson(chroot, elsewhere / "x.mp4", (1280, 720), 30)
    assert [text for _, _, text in vtt] == ["q = 1", "\u00d7 i", "q = i", "\u00d7 j", "i j = k"]
    assert [title for _, title in marks] == ["q = 1", "q = i", "i j = k"]

    small = ("--fps", "4", "--resolution", "64x36")
    voiced = chroot.blender(
        "--command", "qd", "render", "--program", "i j", "--voice", *small, "--out", "v.mp4", **alone
    )
    assert re.search(
        r"its voice \(eSpeak NG 1\.52\.0 en-us\) and narration captions/v-narration\.vtt", voiced.stdout
    ), voiced.stdout
    check_voice(elsewhere / "v.mp4", elsewhere / "captions" / "v-narration.vtt")

    for out in ("twin.html", "still.png"):  # a web twin (three.js from the extension) and a still
        chroot.blender(
            "--command", "qd", "render", "--program", "i", "--fps", "6", "--resolution", "160x90", "--out", out, **alone
        )
    assert (elsewhere / "twin.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert chroot.probe(elsewhere / "still.png") == (1, 160, 90)

    session = chroot.blender("-b", "--python-expr", RENDER_LESSON, "--", elsewhere / "op" / "y.mp4", **alone)
    result = result_of(session.stdout)
    assert result["render"] == result["voiced"] == ["FINISHED"]
    assert result["objects"] == ["Camera", "Cube", "Light"]  # the file untouched
    assert "Render Lesson: wrote the movie" in session.stdout
    assert result["bad"].startswith("Error: Program 'k q' is neither a preset") and "--program" not in result["bad"]
    check_lesson(chroot, elsewhere / "op" / "y.mp4", (160, 90), 8)
    check_voice(elsewhere / "op" / "w.mp4", elsewhere / "op" / "captions" / "w-narration.vtt")
    assert sorted(p.relative_to(elsewhere).as_posix() for p in elsewhere.rglob("*")) == [
        *("captions", "captions/twin.vtt", "captions/v-narration.vtt", "captions/v.srt", "captions/v.vtt"),
        *("captions/x.srt", "captions/x.vtt", "op", "op/captions", "op/captions/w-narration.vtt"),
        *("op/captions/w.srt", "op/captions/w.vtt", "op/captions/y.srt", "op/captions/y.vtt"),
        *("op/w.mp4", "op/y.mp4", "still.png", "twin.html", "v.mp4", "x.mp4"),
    ]


def test_the_command_line_names_itself_and_refuses_what_it_does_not_know(chroot, tmp_path):
    _, user = chroot.build_and_install(tmp_path)
    helped = chroot.blender("--command", "qd", "--help", user=user)
    assert "usage: blender --command qd SUBCOMMAND" in helped.stdout and "render" in helped.stdout
    for argv, said in (
        (["-c", "qd", "frob"], "blender -c qd: error: unknown subcommand 'frob'"),
        (["--command", "qd"], "blender --command qd: error: no subcommand"),
        (["--command", "qd", "render", "--fps", "0"], "blender --command qd render: error: --fps must be between"),
    ):
        result = chroot.run("blender", *argv, env={"BLENDER_USER_RESOURCES": str(user)}, check=False)
        errors = [line for line in result.stdout.splitlines() if ": error: " in line]
        assert result.returncode == 2 and len(errors) == 1 and errors[0].startswith(said), result.stdout
    listed = chroot.blender("--command", "qd", "render", "--help", user=user).stdout
    assert listed.startswith("usage: blender --command qd render [-h] [--program PROGRAM]")


def test_a_farm_bundle_from_the_installed_extension_joins_with_its_ffmpeg(chroot, tmp_path):
    """The bundle `qd render --farm-bundle` writes carries the installed package: run by `openjd
    run` (on the host) with the chroot's Blender, alone, as its workers, the Join step finds the
    extension's ffmpeg and marks the chapters."""
    _, user = chroot.build_and_install(tmp_path)
    bundle = tmp_path / "bundle"
    lesson = ["--program", "i", "--fps", "10", "--resolution", "64x36"]
    chroot.blender("--command", "qd", "render", *lesson, "--farm-bundle", bundle, "--out", "lesson.mp4", user=user)
    carried = bundle / "qd" / "qd_addon" / "pipeline" / "render.py"
    package = user / "extensions" / "user_default" / "quaternion_demonstrator"
    assert carried.read_bytes() == (package / "qd_addon" / "pipeline" / "render.py").read_bytes()
    workers = tmp_path / "blender"
    command = chroot.command("/usr/bin/blender", env={"BLENDER_USER_RESOURCES": str(user)}, alone=True)
    workers.write_text(f'#!/bin/sh\nexec {shlex.join(map(str, command))} "$@"\n')
    workers.chmod(0o755)
    result = subprocess.run(
        [Path(sys.executable).with_name("openjd"), "run", bundle / "template.yaml", "-p", f"Blender={workers}"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout[-4000:]
    check_lesson(chroot, bundle / "output" / "lesson.mp4", (64, 36), 10)
    assert yaml.safe_load((bundle / "template.yaml").read_text())["steps"][1]["name"] == "Join"
