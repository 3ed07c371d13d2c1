"""Writing what --out asks for: an H.264 movie, one still, or a folder of numbered PNG frames,
and the farm-ready .blend. This is the one place where outputs are written: each is rendered
under a temporary name beside its final one, checked (a movie decoded by Blender's reader for
its frame count and size, PNGs read back whole, a .blend's structure and scenes), and only then
renamed over the previous output (see ``safe_write``); a failure keeps the previous output."""

import contextlib
import errno
import fractions
import io
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import wave
from pathlib import Path

import bpy

from .. import safe_write, system
from ..presentation import captions
from . import engines, regions
from .bake import bake_scene
from .cli import UsageError, quiet
from .holds import distinct_frames
from .progress import Progress

FRAME_NAME = re.compile(r"frame_(\d{4,})\.png")
BLENDER_PATH_MAX = 1013  # bytes in a path Blender renders to exactly: less than its FILE_MAX (1024 with the
# final NUL) by the room its path functions keep for a frame number and an extension; longer is cut and written elsewhere
LONGEST_FRAME_NAME = len("frame_1048574.png")  # Blender's last frame


def frame_name(frame):
    return f"frame_{frame:04d}.png"


def form_of(path):
    """'movie' (.mp4), 'still' (.png), 'frames' (a folder) or 'html' (a web twin); UsageError for
    another suffix."""
    suffix = path.suffix.lower()
    forms = {"": "frames", ".mp4": "movie", ".png": "still", ".html": "html"}
    if suffix not in forms:
        raise UsageError(f"--out {path}: expected a .mp4, .png or .html file, or a folder")
    return forms[suffix]


def check_writable(path):
    """UsageError unless ``path`` (a file or a folder to create) can be written: its folder, or
    the nearest one that exists, takes a new file, and its names fit a file system's limit and
    Windows' rules (``safe_write.check_names``, on every system)."""
    try:
        safe_write.check_names(path)
    except ValueError as error:
        raise UsageError(f"cannot write {error}") from None
    folder = path if not path.suffix else path.parent
    existing = folder
    while not existing.exists():
        existing = existing.parent
    try:
        if not existing.is_dir():
            raise OSError(f"{existing} is not a folder")
        with tempfile.TemporaryFile(dir=existing):  # access() says yes to root even on /proc
            pass
    except OSError as error:
        raise UsageError(f"cannot write {path}: {error}") from None
    too_long = [part for part in path.parts if len(os.fsencode(part)) > safe_write.NAME_MAX]
    if too_long:
        raise UsageError(
            f"cannot write {path}: a name is {len(os.fsencode(too_long[0]))} bytes, past {safe_write.NAME_MAX}"
        )


def folder_output(folder, chunk=None):
    """The folder a run writes its frames into: ``folder``, or the folder a link there points to
    (its temporaries then beside that folder, on its file system). NotOurs for anything there
    that is not a run's (see ``safe_write.check_folder``); UsageError for a whole run into a
    mount point, which cannot be replaced whole. ``chunk``: the frames (first, last) a chunk writes."""
    if system.is_link(folder) and folder.is_dir():  # a symbolic link, or on Windows a junction
        folder = folder.resolve()
    if chunk is None and os.path.ismount(folder):
        raise UsageError(
            f"--out {folder} is a mount point, which a whole run cannot replace: give a folder inside it, or --frames A:B"
        )

    def ours(name):
        if name == JOIN_PLAN:  # the plan for --join, which a run writes with its frames
            return True
        match = FRAME_NAME.fullmatch(name)
        return match is not None and (chunk is None or chunk[0] <= int(match.group(1)) <= chunk[1])

    safe_write.check_folder(folder, ours, whole=chunk is None)
    return folder


def check_path_lengths(files, folders, blender_writes):
    """UsageError unless every path a run makes for these outputs fits the system's limit
    (``safe_write.check_lengths``) and every path Blender is given fits BLENDER_PATH_MAX: the
    temporaries of the ``files`` whose suffix is in ``blender_writes`` (a .blend's own temporary
    has one byte more), and the frames inside the temporary folders of ``folders`` ({path: the
    folder its temporary is made in})."""
    try:
        for final in files:
            safe_write.check_lengths(final)
        for final, within in folders.items():
            safe_write.check_lengths(final, folder=True, within=within, inner=LONGEST_FRAME_NAME)
    except ValueError as error:
        raise UsageError(f"cannot write {error}") from None
    files = [final for final in files if final.suffix in blender_writes]
    paths = [
        (final, len(os.fsencode(os.path.abspath(final.parent))) + 2 + safe_write.temporary_name_length(final))
        for final in files
    ]
    paths += [
        (
            final,
            len(os.fsencode(os.path.abspath(within)))
            + 2
            + safe_write.temporary_name_length(final)
            + LONGEST_FRAME_NAME,
        )
        for final, within in folders.items()
    ]
    for final, length in paths:
        if length > BLENDER_PATH_MAX:
            raise UsageError(
                f"cannot write {final}: Blender would be given paths of {length} bytes there, past its "
                f"{BLENDER_PATH_MAX}: choose a shorter path"
            )


def render_size(scene):
    render = scene.render
    return tuple(
        round(side * render.resolution_percentage / 100) for side in (render.resolution_x, render.resolution_y)
    )


def render_still(scene, frame, out, verbose=False):
    """Render ``frame`` to the PNG ``out``; returns [out]."""
    _still_settings(scene)
    scene.frame_set(frame)
    with safe_write.writing(out) as partial, quiet(verbose):
        progress = Progress(1, stream=sys.stdout, phase="rendering")
        _render_to(scene, partial)
        progress.frame_done()
        progress.finish()
        safe_write.check_png(partial, render_size(scene))
        safe_write.replace(partial, out)
    return [out]


def blender_output_path(path, owner=None):
    """``path`` absolute, as an output setting of ``owner`` (default: a scene's render output)
    reads it exactly: its braces doubled where the setting expands templates ({blend_name},
    Blender 4.5 and newer; a # in a folder's name is left as it is)."""
    text = os.path.abspath(path)
    setting = (owner or bpy.types.RenderSettings).bl_rna.properties["filepath"]
    if getattr(setting, "is_path_supports_templates", False):
        text = text.replace("{", "{{").replace("}", "}}")
    return text


# Blender's PNG compression: zlib's middle level for frames kept (files within a few percent of
# its highest level's, in a fraction of its time), its fastest for frames an encoder reads once.
KEPT_COMPRESSION, PASSING_COMPRESSION = 50, 20


def _still_settings(scene, compression=KEPT_COMPRESSION):
    """PNG frames in RGB, without dithering noise (which PNG cannot compress), at Blender's
    ``compression`` (0 to 100)."""
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "IMAGE"
    image.file_format = "PNG"
    image.color_mode, image.compression = "RGB", compression
    scene.render.dither_intensity = 0.0


def _render_to(scene, path):
    scene.render.filepath = blender_output_path(path)
    bpy.ops.render.render(write_still=True)


def render_animation(
    scene, start, end, out, form, whole=True, verbose=False, chapters=None, join_plan=None, audio=None, soft=None
):
    """Render frames ``start`` to ``end`` as a movie or a folder of frames; the paths written.
    A folder is replaced as a whole, or with ``whole`` False (a chunk) only the chunk's frames
    (rendered in a temporary folder inside it where it exists: on its file system).
    A frame that renders like the one before it (a hold) is not rendered again but linked.
    ``chapters``: [(seconds, title)] for the movie's metadata; ``audio``: a recording (a path) for
    the movie's sound, from its first frame; ``soft``: cues for the movie's own subtitle track
    (``--captions soft``). ``join_plan``: the text of what ``--join`` needs (``farm.JOIN_PLAN``),
    written into the folder with the frames."""
    frames = list(range(start, end + 1))
    new = distinct_frames(scene, frames)
    _still_settings(scene, PASSING_COMPRESSION if form == "movie" else KEPT_COMPRESSION)
    if form == "movie":
        with safe_write.writing(out) as partial, quiet(verbose):
            fps = scene.render.fps / scene.render.fps_base
            write_movie(
                lambda stills: _render_frames_to(scene, frames, new, stills),
                frames,
                partial,
                out,
                fps,
                render_size(scene),
                chapters,
                audio,
                soft,
            )
            safe_write.replace(partial, out)
        return [out]
    within = out if not whole and out.is_dir() else None
    with safe_write.writing(out, folder=True, within=within) as partial, quiet(verbose):
        names = _render_frames_to(scene, frames, new, partial)
        announce("verifying the frames")
        for name in names:
            try:
                safe_write.check_png(partial / name, render_size(scene))
            except (safe_write.Damaged, OSError) as error:
                raise safe_write.Damaged(f"{name}: {getattr(error, 'strerror', None) or error}") from None
        carried = names + ([write_join_plan(partial, join_plan)] if join_plan is not None else [])
        if whole:
            safe_write.replace(partial, out)
        else:
            safe_write.replace_each(partial, carried, out)
    return [out / name for name in names]


def announce(phase):
    """A phase of the work with no frame count of its own, on a line of its own."""
    print(phase, file=sys.stdout, flush=True)


JOIN_PLAN = "qd-join.json"  # beside a folder's frames: what --join needs to make the movie


def write_join_plan(folder, text):
    """Write the join plan's ``text`` into ``folder`` and read it back; its name."""
    path = folder / JOIN_PLAN
    path.write_text(text, encoding="utf-8", newline="\n")
    if path.read_text(encoding="utf-8") != text:
        raise safe_write.Damaged(f"{JOIN_PLAN} does not read back as written")
    return JOIN_PLAN


def write_movie(fill, frames, partial, out, fps, size, chapters=None, audio=None, soft=None):
    """The movie ``partial`` (the temporary of ``out``) of ``frames``: ``fill(folder)`` puts them in
    a new temporary folder beside ``out`` as frame_NNNN.png, they are encoded, and the movie is
    decoded for its frame count and ``size``; with ``audio`` (a recording's path), its sound track
    too; with ``soft`` (cues), its subtitle track, read back as those cues."""
    stills = safe_write.temporary(out.with_suffix(""), folder=True)
    try:
        fill(stills)
        announce("encoding the movie")
        encode(stills, frames, partial, fps, chapters, audio, soft)
    finally:
        safe_write.discard(stills)
    announce("verifying the movie")
    check_movie(partial, len(frames), size)
    if audio is not None:
        check_sound(partial)
    if soft:
        check_subtitle_track(partial, soft)


def _render_frames_to(scene, frames, new, folder):
    """Render the new frames into the (new, empty) ``folder`` as frame_NNNN.png, each only where
    it changed from the frame rendered before it (``regions``), linking each repeated frame to
    the one before it; the names, in order. Damaged if the folder is removed
    or replaced meanwhile (Blender would make it again and write there). Under Workbench's FXAA,
    a frame shown once (in motion) is rendered without anti-aliasing, which halves its time; a
    held frame keeps FXAA."""
    made = os.stat(folder)
    progress = Progress(
        len(frames), weights=[1.0 if fresh else 0.0 for fresh in new], stream=sys.stdout, phase="rendering"
    )
    names = [frame_name(frame) for frame in frames]
    smoothing = scene.display.render_aa
    held = [n + 1 < len(frames) and not new[n + 1] for n in range(len(frames))]
    try:
        with regions.Regions(scene, render_size(scene)) as renderer:
            for n, (frame, fresh) in enumerate(zip(frames, new)):
                _still_there(folder, made)
                if fresh:
                    scene.frame_set(frame)
                    scene.display.render_aa = anti_aliasing(scene, smoothing, held[n])
                    renderer.render(folder / names[n], _render_to)
                else:
                    link_or_copy(folder / names[n - 1], folder / names[n])
                progress.frame_done(renderer.fraction if fresh else None)
    finally:
        scene.display.render_aa = smoothing
    _still_there(folder, made)
    missing = [name for name in names if not (folder / name).is_file()]
    if missing:
        raise safe_write.Damaged(f"{missing[0]} and {len(missing) - 1} other frames were not written")
    progress.finish()
    return names


def link_or_copy(source, target):
    """``target`` made a hard link to ``source`` (a hold, encoded once), or a copy of it where
    there can be none: across file systems, or on one without hard links (FAT and exFAT: USB sticks)."""
    try:
        os.link(source, target)
    except OSError:
        shutil.copyfile(source, target)


def anti_aliasing(scene, smoothing, held):
    """Workbench's anti-aliasing for a frame: a frame shown once (in motion) renders without
    FXAA, which halves its time; a held frame, and every other engine, keeps ``smoothing``."""
    in_motion = scene.render.engine == "BLENDER_WORKBENCH" and smoothing == "FXAA" and not held
    return "OFF" if in_motion else smoothing


def _still_there(folder, made):
    try:
        same = os.path.samestat(os.stat(folder), made)
    except FileNotFoundError:
        same = False
    if not same:
        raise safe_write.Damaged(f"its temporary folder {folder.name} was removed during the run")


def encode(folder, frames, out, fps, chapters=None, audio=None, soft=None):
    """H.264 from the numbered frames in ``folder``, with chapter marks: with the ffmpeg of
    imageio-ffmpeg where it is installed (fast), else through Blender's own sequencer; with
    ``audio`` (a recording's path) as its AAC sound; with ``soft`` (cues) as its subtitle track
    (mov_text, on by default)."""
    ffmpeg = ffmpeg_executable()
    if ffmpeg is None:  # a Blender without the extension's imageio-ffmpeg (or its binary)
        return _encode_in_blender(folder, frames, out, fps, chapters, audio, soft)
    inputs, options = _tracks(folder, chapters, len(frames) / fps, soft)
    command = [
        ffmpeg,
        "-f",
        "concat",
        "-safe",
        "0",  # the list's per-file options
        "-i",
        "file:" + _write_concat_list(folder, frames, fps).name,  # read in the folder: see _write_concat_list
        *inputs,
        *options,
        "-vf",
        f"fps={frame_rate(fps)}",
        "-frames:v",
        str(len(frames)),
        "-c:v",
        "libx264",
        "-pix_fmt",
        "yuv420p",
        "-crf",
        "17",  # as the sequencer path (PERC_LOSSLESS): a dark tag within 3/255 of its frame
        "-preset",
        "veryfast",  # as small as medium here (flat colours), the encode a fifth quicker
    ]
    _ffmpeg(command, out, "encode", cwd=folder)
    if audio is not None:
        mux_audio(ffmpeg, out, audio)
    return None


SUBTITLE_TRACK = ("eng", "captions")  # the soft track's language and title


def _tracks(folder, chapters, seconds, soft):
    """(inputs, options) that give a movie read as input 0 (its video, and its sound if it has
    one) ``chapters`` ([(seconds, title)]) as its chapter marks and ``soft`` (cues) as its
    subtitle track, mov_text, on by default; the files they read are written in ``folder``."""
    inputs, index = [], 1
    options = ["-map", "0:v", "-map", "0:a?"] if chapters or soft else []
    if chapters:
        metadata = folder / "chapters.txt"
        metadata.write_text(captions.ffmetadata(chapters, seconds), encoding="utf-8", newline="\n")
        inputs += ["-f", "ffmetadata", "-i", ffmpeg_path(metadata)]
        options += ["-map_metadata", str(index), "-map_chapters", str(index)]
        index += 1
    if soft:
        track = folder / "captions.srt"
        track.write_text(captions.srt(soft), encoding="utf-8", newline="\n")
        language, title = SUBTITLE_TRACK
        inputs += ["-f", "srt", "-i", ffmpeg_path(track)]
        options += ["-map", f"{index}:s", "-c:s", "mov_text", "-metadata:s:s:0", f"language={language}"]
        options += ["-metadata:s:s:0", f"title={title}", "-disposition:s:0", "default"]
    return inputs, options


def held_runs(folder, frames):
    """[(name, count)]: the frames in ``folder`` as runs of one file, a hold being a frame linked to
    the frame before it (the same inode), in order."""
    runs, previous = [], None
    for frame in frames:
        name = frame_name(frame)
        found = os.stat(folder / name)
        if runs and (found.st_dev, found.st_ino) == previous:
            runs[-1][1] += 1
        else:
            runs.append([name, 1])
        previous = (found.st_dev, found.st_ino)
    return [tuple(run) for run in runs]


def concat_list(runs, fps):
    """ffmpeg's concat list of ``runs`` ([(file name, frame count)]) at ``fps``: each file read once
    and shown for its run, so a held frame is decoded once however long it is held. Each entry
    lasts from its first frame's time to the next run's, in whole microseconds, so the times do
    not drift; the image demuxer reads at ``fps``, whose time base makes them exact frames; the last
    file is named twice (the concat demuxer ends at the start of the last entry otherwise)."""
    lines, start, rate = ["ffconcat version 1.0"], 0, f"option framerate {frame_rate(fps)}"
    for name, count in runs:
        begin, end = round(start * 1e6 / fps), round((start + count) * 1e6 / fps)
        lines += [f"file {name}", rate, f"duration {(end - begin) / 1e6:.6f}"]
        start += count
    lines += [f"file {runs[-1][0]}", rate]
    return "\n".join(lines) + "\n"


def frame_rate(fps):
    """``fps`` as ffmpeg reads a rate exactly: a fraction (29.97... as 30000/1001)."""
    return str(fractions.Fraction(fps).limit_denominator(1001))


def _write_concat_list(folder, frames, fps):
    """The concat list of the frames in ``folder``, written there; its path. ffmpeg reads it in
    that folder (``_ffmpeg``'s cwd) and finds the frames beside it: the list's names are relative,
    since ffmpeg resolves a name against the list's address as a URL, which a folder named with a
    '#', a '%' or a newline would not survive."""
    path = folder / "frames.ffconcat"
    path.write_text(concat_list(held_runs(folder, frames), fps), encoding="utf-8", newline="\n")
    return path


def _ffmpeg(command, out, doing, cwd=None):
    """Run an ffmpeg ``command`` (its inputs and codecs) writing the MP4 ``out``, in the folder
    ``cwd`` (default: this process's); Damaged if it fails, OSError ENOSPC for a full disk."""
    command = [command[0], "-nostdin", "-y", "-loglevel", "error", *command[1:]]
    command += ["-movflags", "+faststart", "-f", "mp4", ffmpeg_path(out)]
    result = subprocess.run(command, capture_output=True, text=True, errors="replace", cwd=cwd)
    if result.returncode != 0:
        if "No space left on device" in result.stderr:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        raise safe_write.Damaged(f"ffmpeg could not {doing} the movie: {' '.join(result.stderr.split())[-300:]}")


def ffmpeg_path(path):
    """``path`` as ffmpeg reads a file's name exactly: absolute, through its file: protocol (a
    name such as 'http:x' is not taken for another protocol)."""
    return "file:" + os.path.abspath(path)


AUDIO_SUFFIXES = (".wav", ".mp3", ".m4a", ".ogg")
SAMPLE_RATES = (8000, 384000)  # samples a second a recording may have: from a telephone's to a studio's


def ffmpeg_executable():
    """The ffmpeg of imageio-ffmpeg (the extension bundles its wheel; the checkout's environments
    install it), or None without the package or a working binary. An installer that keeps no
    permission bits (Blender installs an extension's wheels with zipfile) leaves the bundled
    binary unable to run: it is given the execute bits its read bits allow."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    for binary in (Path(imageio_ffmpeg.__file__).parent / "binaries").glob("ffmpeg*"):
        with contextlib.suppress(OSError):  # a read-only install keeps its modes
            mode = binary.stat().st_mode
            if stat.S_ISREG(mode) and not mode & stat.S_IXUSR:
                binary.chmod(mode | (mode & 0o444) >> 2)
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return None


def _probe_sound(path):
    """(seconds, has a sound stream, its sample rate) of a media file as an ffmpeg reads it, for a
    Blender whose bpy has no audio library (``aud``; the bpy module of 4.2 has none); None
    without an ffmpeg."""
    ffmpeg = ffmpeg_executable() or shutil.which("ffmpeg")
    if ffmpeg is None:
        return None
    result = subprocess.run(
        [ffmpeg, "-hide_banner", "-i", ffmpeg_path(path)], capture_output=True, text=True, errors="replace"
    )
    duration = re.search(r"Duration: (\d+):(\d+):(\d+(?:\.\d+)?)", result.stderr)
    seconds = 3600 * int(duration[1]) + 60 * int(duration[2]) + float(duration[3]) if duration else 0.0
    stream = re.search(r"Stream #\S+.*: Audio: [^\n]*?(\d+) Hz", result.stderr)
    return seconds, stream is not None, int(stream[1]) if stream else 0


def _probe_wave(path):
    """(seconds, True, sample rate) of a .wav recording read by Python's own wave module; None for another file."""
    try:
        with wave.open(str(path), "rb") as recording:
            rate = recording.getframerate()
            return recording.getnframes() / rate, True, rate
    except (wave.Error, EOFError, OSError, ZeroDivisionError):
        return None


def can_mux_audio():
    """Whether a movie can carry sound here: imageio-ffmpeg's ffmpeg muxes it, else Blender's
    sequencer, which needs a Blender built with its audio library (the bpy module of 4.2 is not)."""
    if ffmpeg_executable() is None:
        return bool(getattr(bpy.app.build_options, "audaspace", True))
    return True


def audio_seconds(path):
    """How long the recording at ``path`` lasts, in seconds (read by Blender's audio library, or
    an ffmpeg where bpy has none); UsageError naming it if it is not a recording qd takes, does
    not read, or has a sample rate outside SAMPLE_RATES (an encoder would drop its sound)."""
    if path.suffix.lower() not in AUDIO_SUFFIXES:
        raise UsageError(f"--audio {path}: expected a {', '.join(AUDIO_SUFFIXES)} recording")
    try:
        import aud
    except ImportError:
        probed = _probe_sound(path) or _probe_wave(path)
        if probed is None or not probed[1]:
            raise UsageError(f"--audio {path}: cannot read it as a recording") from None
        seconds, _, rate = probed
    else:
        try:
            sound = aud.Sound(str(path))
            rate = sound.specs[0]
            samples = sound.length
        except aud.error as error:
            raise UsageError(f"--audio {path}: cannot read it as a recording ({error})") from None
        seconds = samples / rate if rate > 0 and samples > 0 else 0.0
    if not SAMPLE_RATES[0] <= rate <= SAMPLE_RATES[1]:
        raise UsageError(
            f"--audio {path}: its sample rate is {rate:g} Hz; a recording here has {SAMPLE_RATES[0]} to "
            f"{SAMPLE_RATES[1]} samples per second"
        )
    if seconds <= 0:
        raise UsageError(f"--audio {path}: the recording is empty")
    return seconds


def mux_audio(ffmpeg, movie, audio):
    """Give ``movie`` (an H.264 .mp4, its chapters kept) the recording ``audio`` as AAC sound,
    in place: written beside it under a temporary name, then renamed over it."""
    muxed = safe_write.temporary(movie)
    try:
        command = [ffmpeg, "-i", ffmpeg_path(movie), "-i", ffmpeg_path(audio), "-map", "0:v", "-map", "0:s?"]
        command += ["-map", "1:a", "-map_chapters", "0", "-c:v", "copy", "-c:s", "copy", "-c:a", "aac", "-b:a", "160k"]
        _ffmpeg(command, muxed, "add the audio to")
        os.replace(muxed, movie)
    finally:
        safe_write.discard(muxed)


def check_sound(path):
    """safe_write.Damaged unless Blender's audio library (or an ffmpeg, where bpy has none) reads a
    sound track from the movie ``path``."""
    try:
        import aud
    except ImportError:
        probed = _probe_sound(path)
        if probed is not None and not (probed[1] and probed[0] > 0):
            raise safe_write.Damaged("the movie has no sound track that decodes") from None
        return
    try:
        length = aud.Sound(str(path)).length
    except aud.error:
        raise safe_write.Damaged("the movie has no sound track that decodes") from None
    if length <= 0:
        raise safe_write.Damaged("the movie's sound track is empty")


def _add_sound_strip(editor, audio):
    """The recording ``audio`` as a sound strip from the encoder scene's first frame."""
    strips = editor.strips if hasattr(editor, "strips") else editor.sequences  # renamed in Blender 5.0
    strips.new_sound("QD Sound", str(audio), 2, 1)


def _sound_settings(scene):
    ffmpeg = scene.render.ffmpeg
    ffmpeg.audio_codec, ffmpeg.audio_channels, ffmpeg.audio_bitrate = "AAC", "STEREO", 160


def _encode_in_blender(folder, frames, out, fps, chapters=None, audio=None, soft=None):
    """The frames through Blender's sequencer in a scene of its own, whose colour management
    passes them through unchanged (``_pass_colours_through``); chapter marks and the subtitle
    track (``soft``) added by remuxing with an ffmpeg on PATH (Blender's FFmpeg writer has
    neither), or for the marks a line saying they are missing (a soft track is refused before
    any work without an ffmpeg: ``can_add_subtitle_track``)."""
    names = [frame_name(frame) for frame in frames]
    size = render_size(bpy.context.scene)
    encoder = bpy.data.scenes.new("QD Encoder")
    try:
        encoder.render.resolution_x, encoder.render.resolution_y = size
        encoder.render.resolution_percentage = 100
        encoder.render.fps, encoder.render.fps_base = round(fps * 1000), 1000.0
        editor = encoder.sequence_editor_create()
        strips = editor.strips if hasattr(editor, "strips") else editor.sequences  # renamed in Blender 5.0
        strip = strips.new_image("QD Frames", str(folder / names[0]), 1, 1)
        for name in names[1:]:
            strip.elements.append(name)
        encoder.frame_start, encoder.frame_end = 1, len(names)
        _pass_colours_through(encoder, strip)
        _movie_settings(encoder)
        if audio is not None:
            _add_sound_strip(editor, audio)
            _sound_settings(encoder)
        encoder.render.filepath = blender_output_path(out)
        bpy.ops.render.render(animation=True, scene=encoder.name)
    finally:
        bpy.data.scenes.remove(encoder)
    if chapters or soft:
        _remux(folder, out, chapters, len(frames) / fps, soft)


def _pass_colours_through(encoder, strip):
    """The sequencer works in the frames' own colour space and shows it by the Standard view
    (no look, exposure 0, gamma 1), without dithering: each pixel is written as the frame has it.
    A new scene's view is AgX, which greys the frames (231,234,238 becomes 187,188,191)."""
    engines.standard_view(encoder)
    frames_space = getattr(strip, "colorspace_settings", None)
    if frames_space is not None:
        encoder.sequencer_colorspace_settings.name = frames_space.name
    encoder.render.dither_intensity = 0.0


def _remux(folder, movie, chapters, seconds, soft):
    """Remux ``movie`` with chapter marks and the subtitle track through the ffmpeg on PATH;
    without one, say the marks are missing."""
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        if soft:
            raise UsageError("--captions soft: no ffmpeg to add the subtitle track with (install one on PATH)")
        print("no ffmpeg (neither imageio-ffmpeg's nor one on PATH), so the movie has no chapter marks")
        return
    remuxed = folder / "remuxed.mp4"
    inputs, options = _tracks(folder, chapters, seconds, soft)
    _ffmpeg([ffmpeg, "-i", ffmpeg_path(movie), *inputs, *options, "-c:v", "copy", "-c:a", "copy"], remuxed, "remux")
    os.replace(remuxed, movie)


def subtitle_ffmpeg():
    """An ffmpeg that writes and reads a movie's subtitle track: imageio-ffmpeg's, else the one on
    PATH; None without either."""
    return ffmpeg_executable() or shutil.which("ffmpeg")


def can_add_subtitle_track():
    """Whether a movie can be given its own subtitle track here (``--captions soft``)."""
    return subtitle_ffmpeg() is not None


def read_subtitle_track(movie):
    """The cues of ``movie``'s first subtitle track, decoded by an ffmpeg to SubRip; [] without one."""
    ffmpeg = subtitle_ffmpeg()
    command = [ffmpeg, "-nostdin", "-loglevel", "error", "-i", ffmpeg_path(movie), "-map", "0:s:0?", "-f", "srt", "-"]
    result = subprocess.run(command, capture_output=True, text=True, encoding="utf-8", errors="replace")
    if result.returncode != 0 and "does not contain any stream" in result.stderr:
        return []
    if result.returncode != 0:
        raise safe_write.Damaged(f"ffmpeg cannot read the movie's subtitles: {' '.join(result.stderr.split())[-200:]}")
    try:
        return captions.parse_subtitles(result.stdout.replace("\r\n", "\n"))
    except ValueError as error:
        raise safe_write.Damaged(f"the movie's subtitle track does not read back: {error}") from None


def check_subtitle_track(movie, cues):
    """safe_write.Damaged unless ``movie``'s subtitle track reads back as ``cues`` (their times to
    the millisecond, their words as SubRip carries them)."""
    found = [(cue.start, cue.end, cue.text.replace(captions.WORD_JOINER, "")) for cue in read_subtitle_track(movie)]
    expected = [(cue.start, cue.end, cue.text) for cue in captions.as_written(cues)]
    if len(found) != len(expected) or any(
        abs(a[0] - b[0]) > 1 or abs(a[1] - b[1]) > 1 or a[2] != b[2] for a, b in zip(found, expected)
    ):
        raise safe_write.Damaged(f"the movie's subtitle track holds {len(found)} cues, not the {len(expected)} written")


def _movie_settings(scene):
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "VIDEO"
    image.file_format = "FFMPEG"
    ffmpeg = scene.render.ffmpeg
    ffmpeg.format, ffmpeg.codec = "MPEG4", "H264"
    ffmpeg.constant_rate_factor = "PERC_LOSSLESS"  # CRF 17, as near as its choices come to the CRF 18 of the other path
    ffmpeg.ffmpeg_preset = "GOOD"


def write_subtitles(movie, cues):
    """The captions of ``movie`` as WebVTT and SRT (captions/x.vtt and captions/x.srt beside it:
    ``captions.subtitle_file``, where no player loads them by itself), the same cues and timing;
    each read back before it replaces anything. The paths."""
    return [
        write_cues(captions.subtitle_file(movie, suffix), cues, writer)
        for suffix, writer in ((".vtt", captions.webvtt), (".srt", captions.srt))
    ]


def write_cues(final, cues, writer=captions.webvtt):
    """The ``cues`` as the subtitle file ``final`` (``writer``: ``captions.webvtt`` or ``srt``),
    its folder made if missing, read back before it replaces anything; its path."""
    final.parent.mkdir(exist_ok=True)
    with safe_write.writing(final) as partial:
        partial.write_text(writer(cues), encoding="utf-8", newline="\n")
        try:
            read_back = captions.parse_subtitles(partial.read_text(encoding="utf-8"))
        except ValueError as error:
            raise safe_write.Damaged(str(error)) from None
        if read_back != captions.as_written(cues):
            raise safe_write.Damaged("the subtitles do not read back as written")
        safe_write.replace(partial, final)
    return final


def check_movie(path, count, size):
    """safe_write.Damaged unless Blender's movie reader decodes ``count`` frames of ``size`` from ``path``."""
    try:
        clip = bpy.data.movieclips.load(str(path))
    except RuntimeError:
        raise safe_write.Damaged("the movie does not decode") from None
    try:
        found = clip.frame_duration, tuple(clip.size)
    finally:
        bpy.data.movieclips.remove(clip)
    if found != (count, tuple(size)):
        raise safe_write.Damaged(
            f"the movie decodes to {found[0]} frames of {found[1][0]}x{found[1][1]}, "
            f"expected {count} of {size[0]}x{size[1]}"
        )


def save_baked(scene, path, verbose=False):
    """Bake the scene for stock Blender and save it (a temporary file, checked and renamed);
    Blender's own lines ("Saved copy as ...") only if ``verbose``."""
    bake_scene(scene)
    scene.render.filepath = "//frames/frame_####"  # beside the .blend, for blender -b scene.blend -a
    _still_settings(scene)  # the frames a farm renders are the ones a local run renders
    with safe_write.writing(path) as partial, quiet(verbose):
        partial.unlink()  # Blender saves through a temporary of its own, and keeps a file it replaces as .blend1
        with contextlib.redirect_stdout(sys.stdout if verbose else io.StringIO()):  # the operator's report
            bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(partial), copy=True, compress=True)
        check_blend(partial, scene.name)
        safe_write.replace(partial, path)
    return path


def check_blend(path, scene_name):
    """safe_write.Damaged unless ``path`` is a whole .blend whose scenes Blender's reader lists."""
    safe_write.check_blend_structure(path)
    try:
        with bpy.data.libraries.load(str(path)) as (found, _):
            scenes = list(found.scenes)
    except (OSError, RuntimeError) as error:
        raise safe_write.Damaged(f"Blender cannot read the .blend: {error}") from None
    if scene_name not in scenes:
        raise safe_write.Damaged(f"the .blend holds the scenes {scenes}, not {scene_name!r}")
