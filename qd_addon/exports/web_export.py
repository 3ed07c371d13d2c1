"""File > Export > Web Twin (.html): the scene's animation as one page that plays it offline.

Thin over ``web_twin.write``, with the three.js vendored in the extension (no network).
"""

from pathlib import Path

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from .. import safe_write
from . import web_twin


class QD_OT_export_web_twin(bpy.types.Operator, ExportHelper):
    """Write the scene's animation, readout and captions as one HTML page that plays offline"""

    bl_idname = "qd.export_web_twin"
    bl_label = "Export Web Twin"
    bl_options = {"REGISTER"}

    filename_ext = ".html"
    filter_glob: StringProperty(default="*.html", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        if context.scene is None or context.scene.camera is None:
            cls.poll_message_set("The scene needs a camera: the twin's first view is the camera's")
            return False
        return True

    def execute(self, context):
        path = Path(bpy.path.abspath(self.filepath))
        if path.suffix.lower() != ".html":
            self.report({"ERROR"}, f"{path}: a web twin is an .html file")
            return {"CANCELLED"}
        scene = context.scene
        try:
            with safe_write.claimed(path), safe_write.claimed(web_twin.captions_path(path)):
                written = web_twin.write(scene, path, title=f"qd: {scene.name}")
        except (ValueError, OSError, safe_write.WriteFailed, safe_write.NotOurs, safe_write.OutputInUse) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"wrote {', '.join(map(str, written))}")
        return {"FINISHED"}


def menu_export(self, context):
    self.layout.operator(QD_OT_export_web_twin.bl_idname, text="Quaternion Demonstrator Web Twin (.html)")


CLASSES = (QD_OT_export_web_twin,)
