"""Render Lesson (``qd.render_lesson``): the lesson renderer from the interface, in the Quaternion
tab and the Render menu.

A thin operator over ``pipeline.lesson_options`` (its settings as the renderer's options, checked
before any work: its Voice and Draft Narration too, the engine, the voice and the captions it
speaks) and ``pipeline.background`` (the render, or the narration's draft, in a Blender of its
own, which never touches the open file). In the interface it is modal: a timer reads the render's progress into
the status bar and the tab while the interface stays live, and Esc stops it, leaving nothing
behind. In the background (a script, ``blender -b``) it runs to completion.
"""

import os
import sys

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from .panel import _QuaternionTab

PROGRAM_NAME = "Render Lesson"  # how the render names itself in its messages
TICK_SECONDS = 0.25
STATUS_UNITS = 20  # the status bar's progress bar, in UI units
DEFAULT_NAME = "lesson.mp4"
DEFAULT_VOICE = "en-us"  # pipeline.espeak's (the property's default, without importing the pipeline here)
_running = {}  # the lesson under way, if any: {"job": its background.Job}


def running():
    """The background.Job of the lesson under way, or None."""
    return _running.get("job")


def _preset_names(_self, _context, text):
    from ..pipeline import presets

    return [(name, preset.description) for name, preset in presets.PRESETS.items() if text.lower() in name.lower()]


def _pace_property(name):
    return FloatProperty(
        name=f"{name.title()} Seconds",
        description=f"Seconds of each {name} (0: the preset's own pace)",
        unit="TIME_ABSOLUTE",
        min=0.0,
        max=60.0,
        default=0.0,
    )


def default_output(blend_path):
    """Where a lesson goes unless told: beside the saved file, else in the home folder."""
    folder = os.path.dirname(blend_path) if blend_path else os.path.expanduser("~")
    return os.path.join(folder, DEFAULT_NAME)


class QD_OT_render_lesson(bpy.types.Operator):
    """Render a lesson movie (or a still, frames or a web twin) of a program or a preset, with its captions and subtitles, in a Blender of its own: the open file is not changed"""

    bl_idname = "qd.render_lesson"
    bl_label = "Render Lesson"
    bl_options = {"REGISTER"}  # no undo step: it changes nothing in the open file

    program: StringProperty(
        name="Program",
        description="A preset (fig1, fig3, hold-k...; default: the tour) or a program such as 'i j -k'",
        default="default",
        search=_preset_names,
        search_options={"SUGGESTION"},
    )
    filepath: StringProperty(
        name="Output",
        description="A .mp4 movie (its .vtt and .srt beside it), a .png still, a folder of frames or an .html web twin",
        subtype="FILE_PATH",
    )
    engine: EnumProperty(
        name="Engine",
        items=(
            ("WORKBENCH", "Workbench", "Fast on any computer"),
            ("EEVEE", "EEVEE", "Shaded and lit, on the GPU"),
            ("CYCLES", "Cycles", "Path traced: the slowest, the GPU if there is one"),
        ),
    )
    quality: EnumProperty(
        name="Quality",
        items=(
            ("FINAL", "Final", "The full resolution and samples"),
            ("PREVIEW", "Preview", "Half the resolution, fewer samples"),
        ),
    )
    resolution_x: IntProperty(name="Width", min=16, max=8192, default=1280, subtype="PIXEL")
    resolution_y: IntProperty(name="Height", min=16, max=8192, default=720, subtype="PIXEL")
    fps: IntProperty(name="Frame Rate", min=1, max=240, default=30)
    multiply_seconds: _pace_property("multiply")
    hold_seconds: _pace_property("hold")
    trick_seconds: _pace_property("trick")
    reset_seconds: _pace_property("reset")
    pause_seconds: _pace_property("pause")
    narration: StringProperty(
        name="Narration",
        description="A WebVTT file of the teacher's cues, one per step (optional)",
        subtype="FILE_PATH",
    )
    audio: StringProperty(
        name="Audio", description="A recording muxed into the movie as its sound (optional)", subtype="FILE_PATH"
    )
    voice: BoolProperty(
        name="Voice",
        description="Speak each step's captions (or the Narration's words) offline with eSpeak NG, each step "
        "held until its speech ends; the movie carries the voice, and NAME-narration.vtt beside it its timing",
        default=False,
    )
    voice_name: StringProperty(
        name="Voice Name",
        description="An eSpeak NG voice: a language (en-us, en-gb, fr, de...), or one with a variant (en-us+f3)",
        default=DEFAULT_VOICE,
    )
    draft_narration: BoolProperty(
        name="Draft Narration",
        description="Instead of rendering, write the voice's narration beside Output, NAME-draft.vtt (a cue a "
        "step: its words and times) and NAME-draft.wav (its sound), to edit or record over; then render "
        "with them as Narration and Audio",
        default=False,
        options={"SKIP_SAVE"},
    )

    @classmethod
    def description(cls, _context, properties):
        if properties.draft_narration:
            return (
                "Draft the lesson's narration: its steps' captions spoken offline, written beside Output as "
                "NAME-draft.vtt and NAME-draft.wav to edit or record over, in a Blender of its own"
            )
        return cls.__doc__

    @classmethod
    def poll(cls, context):
        if running() is not None:
            cls.poll_message_set("A lesson is rendering (Esc stops it)")
            return False
        if not (bpy.app.binary_path or sys.executable):  # what pipeline.background starts
            cls.poll_message_set("No Blender to render in the background")
            return False
        return True

    def invoke(self, context, _event):
        if not self.filepath:
            self.filepath = default_output(bpy.data.filepath)
        confirm = "Draft" if self.draft_narration else "Render"
        return context.window_manager.invoke_props_dialog(self, width=420, confirm_text=confirm)

    def draw(self, _context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        for name in ("program", "filepath", "engine", "quality"):
            layout.prop(self, name)
        column = layout.column(align=True)
        column.prop(self, "resolution_x", text="Resolution X")
        column.prop(self, "resolution_y", text="Y")
        layout.prop(self, "fps")
        column = layout.column(heading="Pace", align=True)
        for name in ("multiply", "hold", "trick", "reset", "pause"):
            column.prop(self, f"{name}_seconds", text=name.title())
        layout.prop(self, "narration")
        layout.prop(self, "audio")
        row = layout.row(heading="Voice")
        row.prop(self, "voice", text="")
        name = row.row()
        name.active = self.voice or self.draft_narration
        name.prop(self, "voice_name", text="")
        layout.prop(self, "draft_narration")

    def _arguments(self):
        from ..pipeline import lesson_options

        return lesson_options.arguments(
            self.program,
            bpy.path.abspath(self.filepath) if self.filepath else "",
            self.engine,
            self.quality,
            (self.resolution_x, self.resolution_y),
            self.fps,
            {name: getattr(self, f"{name}_seconds") for name in lesson_options.PACE},
            narration=bpy.path.abspath(self.narration) if self.narration else "",
            audio=bpy.path.abspath(self.audio) if self.audio else "",
            voice=self.voice_name if self.voice or self.draft_narration else "",
            draft=self.draft_narration,
        )

    def execute(self, context):
        from ..pipeline import background, lesson_options, render
        from ..pipeline.cli import UsageError

        argv = self._arguments()
        try:
            args = render.check_arguments(argv, PROGRAM_NAME)
        except UsageError as error:
            self.report({"ERROR"}, lesson_options.in_the_interface(str(error)))
            return {"CANCELLED"}
        waiting = bpy.app.background or context.window is None
        try:
            job = background.Job(argv, PROGRAM_NAME, render.outputs(args), every_frame=not waiting)
        except OSError as error:
            self.report({"ERROR"}, f"{PROGRAM_NAME}: cannot start a Blender in the background: {error}")
            return {"CANCELLED"}
        if waiting:
            job.wait(echo=_echo)
            return self._finish(job)
        _running["job"] = job
        self._timer = context.window_manager.event_timer_add(TICK_SECONDS, window=context.window)
        self._workspace = context.workspace
        context.window_manager.modal_handler_add(self)
        _show(self._workspace, job)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = running()
        if event.type == "ESC" and event.value == "PRESS":
            job.stop()
            _show(self._workspace, job)
            _redraw_tabs(context)
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        job.update()
        if job.stop_asked is not None:
            job.stop()  # escalates if it has not stopped in time
        if not job.finished:
            _show(self._workspace, job)
            _redraw_tabs(context)
            return {"PASS_THROUGH"}
        self._end(context)
        return self._finish(job)

    def cancel(self, context):
        """Blender ends the operator (a file loaded, the window closed; or its dialog, before any
        render): stop the render and wait for it."""
        if getattr(self, "_timer", None) is None:
            return
        job = running()
        self._end(context)
        if job is not None:
            job.wait(stop=True)
            job.clean_up()

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        _running.clear()
        _show(self._workspace, None)
        _redraw_tabs(context)

    def _finish(self, job):
        from ..pipeline import lesson_options

        done, message = job.outcome()
        said = f"{PROGRAM_NAME}: {lesson_options.in_the_interface(message)}"
        if not done:
            job.clean_up()
            self.report({"WARNING"} if job.stop_asked else {"ERROR"}, said)
            return {"CANCELLED"}
        self.report({"INFO"}, said)
        return {"FINISHED"}


def _echo(stream, line):
    print(line, file=sys.stderr if stream == "stderr" else sys.stdout, flush=True)


def status_text(job):
    """The status bar's words for a job: its phase, and frame n of N in a phase with frames."""
    if job.stop_asked is not None:
        return f"{PROGRAM_NAME}: stopping (nothing will be left behind)"
    if job.progress is not None and job.progress[0] == job.phase:
        phase, done, total = job.progress
        return f"{PROGRAM_NAME}: {phase or 'rendering'} frame {done} of {total}"
    return f"{PROGRAM_NAME}: {job.phase}"


def fraction(job):
    """How much of the phase with frames last reported is done, 0 to 1 (the bar stays where it
    was through a phase of none)."""
    if job.progress is None or not job.progress[2]:
        return 0.0
    return job.progress[1] / job.progress[2]


def _show(workspace, job):
    """The job's progress in the status bar (a bar where Blender's layouts have one), or cleared."""
    try:
        if job is None:
            workspace.status_text_set(None)
            return

        def draw(header, _context):
            row = header.layout.row()
            row.ui_units_x = STATUS_UNITS
            if hasattr(row, "progress"):
                row.progress(factor=fraction(job), text=status_text(job))
            else:
                row.label(text=status_text(job))
            header.layout.label(text="Cancel", icon="EVENT_ESC")

        workspace.status_text_set(draw)
    except ReferenceError:  # the workspace went with a file loaded meanwhile
        pass


def _redraw_tabs(context):
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


class QD_PT_lesson(_QuaternionTab, bpy.types.Panel):
    bl_label = "Lesson Movie"

    def draw(self, context):
        layout = self.layout
        job = running()
        if job is None:
            layout.operator(QD_OT_render_lesson.bl_idname, text="Render Lesson...", icon="RENDER_ANIMATION")
            draft = layout.operator(QD_OT_render_lesson.bl_idname, text="Draft Narration...", icon="SPEAKER")
            draft.draft_narration = True
            return
        if hasattr(layout, "progress"):
            layout.progress(factor=fraction(job), text=status_text(job).removeprefix(f"{PROGRAM_NAME}: "))
        else:
            layout.label(text=status_text(job))
        layout.label(text="Cancel", icon="EVENT_ESC")


def menu_render(self, _context):
    self.layout.separator()
    self.layout.operator(QD_OT_render_lesson.bl_idname, text="Render Lesson...", icon="RENDER_ANIMATION")


CLASSES = (QD_OT_render_lesson, QD_PT_lesson)
