"""File > Export > Web Twin (.html): the scene's animation as one page that plays it offline.

Thin over ``web_twin.write``, with the three.js vendored in the extension (no network). The
page opens on the demonstrator's own view (the paper's eyepoint, every place the belts and
tags reach in the frame, as Add frames the viewport), or on the scene camera's.
"""

import contextlib
from pathlib import Path

import bpy
from bpy.props import EnumProperty, StringProperty
from bpy_extras.io_utils import ExportHelper

from .. import safe_write
from ..blender import placement
from . import web_twin

VIEWS = (
    ("DEMONSTRATOR", "Demonstrator's View", "From the paper's eyepoint, every place the belts and tags reach framed"),
    ("CAMERA", "Scene Camera", "The scene camera's view"),
)


@contextlib.contextmanager
def eyepoint_camera(scene, rigs):
    """The scene's camera, while the context lasts, is one from the paper's eyepoint that frames
    every place ``rigs`` can occupy (``placement.frame_camera``) at the render's aspect; then the
    scene's own camera again, and the one made here gone."""
    data = bpy.data.cameras.new("QD Eyepoint")
    camera = bpy.data.objects.new("QD Eyepoint", data)
    previous = scene.camera
    try:
        scene.collection.objects.link(camera)
        render = scene.render
        size = (render.resolution_x * render.pixel_aspect_x, render.resolution_y * render.pixel_aspect_y)
        placement.frame_camera(camera, rigs, size)
        scene.camera = camera
        yield camera
    finally:
        scene.camera = previous
        bpy.data.objects.remove(camera)
        bpy.data.cameras.remove(data)


class QD_OT_export_web_twin(bpy.types.Operator, ExportHelper):
    """Write the scene's animation, readout and captions as one HTML page that plays offline"""

    bl_idname = "qd.export_web_twin"
    bl_label = "Export Web Twin"
    bl_options = {"REGISTER"}

    filename_ext = ".html"
    filter_glob: StringProperty(default="*.html", options={"HIDDEN"})

    view: EnumProperty(name="First View", items=VIEWS, default="DEMONSTRATOR")

    @classmethod
    def poll(cls, context):
        scene = context.scene
        if scene is None or (scene.camera is None and not placement.rigs(scene)):
            cls.poll_message_set("Add a demonstrator or a camera: the twin's first view is one of theirs")
            return False
        return True

    def execute(self, context):
        path = Path(bpy.path.abspath(self.filepath))
        if path.suffix.lower() != ".html":
            self.report({"ERROR"}, f"{path}: a web twin is an .html file")
            return {"CANCELLED"}
        scene = context.scene
        rigs = placement.rigs(scene)
        if self.view == "CAMERA" and scene.camera is None:
            self.report({"ERROR"}, "The scene has no camera: choose the demonstrator's view")
            return {"CANCELLED"}
        view = eyepoint_camera(scene, rigs) if self.view == "DEMONSTRATOR" and rigs else contextlib.nullcontext()
        try:
            web_twin.check_targets(path)  # before the claims make its folder
            with safe_write.claimed(path), safe_write.claimed(web_twin.captions_path(path)), view:
                written = web_twin.write(scene, path, title=f"qd: {scene.name}")
        except (ValueError, OSError, safe_write.WriteFailed, safe_write.NotOurs, safe_write.OutputInUse) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"wrote {', '.join(map(str, written))}")
        return {"FINISHED"}


def menu_export(self, context):
    self.layout.operator(QD_OT_export_web_twin.bl_idname, text="Quaternion Demonstrator Web Twin (.html)")


CLASSES = (QD_OT_export_web_twin,)
