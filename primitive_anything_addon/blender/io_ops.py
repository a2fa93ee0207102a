"""Export and import an assembly as the core's JSON (File > Export / Import, or the panel).

Export takes the selected primitives, or the primitives made from the selected sources,
from their world matrices (so edits made with G/R/S are kept).  Import builds the same
kind of collection the abstract operator makes, unparented; a file the command line wrote
from a glTF or OBJ input is turned from Y-up to Z-up, as Blender's importers turn that input.
"""
import json
from pathlib import Path

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..core.primitives import count_text
from . import objects


def gather_primitives(context):
    """(primitives, source names) for the selection, without duplicates."""
    found, sources = {}, []
    for obj in context.selected_objects:
        if objects.is_primitive(obj):
            found[obj.name] = obj
            continue
        for coll in objects.result_collections(obj):
            sources.append(obj.name)
            for child in coll.objects:
                if objects.is_primitive(child):
                    found[child.name] = child
    return list(found.values()), sources


def export_metadata(prims, sources):
    meta = {"generator": "Primitive Anything for Blender", "blender_version": bpy.app.version_string}
    names = sources or sorted({c.get(objects.SOURCE_PROP) for o in prims for c in o.users_collection} - {None})
    if names:
        meta["sources"] = names
    for obj in prims:
        for coll in obj.users_collection:
            if objects.SETTINGS_PROP in coll:
                meta["settings"] = json.loads(coll[objects.SETTINGS_PROP])
                return meta
    return meta


class EXPORT_SCENE_OT_primitive_anything_json(bpy.types.Operator, ExportHelper):
    """Save the selected primitives (or those made from the selected objects) as assembly JSON"""

    bl_idname = "export_scene.primitive_anything_json"
    bl_label = "Export Primitive Assembly"
    bl_options = {"REGISTER"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        if not gather_primitives(context)[0]:
            cls.poll_message_set("Select primitives, or an object that has been abstracted")
            return False
        return True

    def execute(self, context):
        from ..core.assembly_io import write_json

        prims, sources = gather_primitives(context)
        if not prims:
            self.report({"ERROR"}, "Nothing to export: select primitives or an abstracted object")
            return {"CANCELLED"}
        try:
            write_json(self.filepath, objects.assembly_from_objects(prims), export_metadata(prims, sources))
        except (OSError, ValueError) as e:
            self.report({"ERROR"}, f"Could not write {self.filepath}: {e}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Exported {count_text(len(prims))} to {self.filepath}")
        return {"FINISHED"}


class IMPORT_SCENE_OT_primitive_anything_json(bpy.types.Operator, ImportHelper):
    """Load an assembly JSON as a collection of editable primitives"""

    bl_idname = "import_scene.primitive_anything_json"
    bl_label = "Import Primitive Assembly"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        from ..core.assembly_io import AssemblyFormatError, importer_up, read_json, up_to_z_matrix

        try:
            assembly, meta = read_json(self.filepath)
        except AssemblyFormatError as e:  # names the file and the first problem
            self.report({"ERROR"}, f"Not a primitive assembly: {e}")
            return {"CANCELLED"}
        except OSError as e:
            self.report({"ERROR"}, f"Could not read {self.filepath}: {e.strerror or e}")
            return {"CANCELLED"}
        if len(assembly) == 0:
            self.report({"ERROR"}, f"{self.filepath} holds no primitives")
            return {"CANCELLED"}
        # The command line's files (they carry up_axis) are in the input file's own frame:
        # turn them as Blender's importer turns that file, so that they line up with it.
        up = importer_up(meta.get("source", "")) if "up_axis" in meta else "z"
        turned = up != "z"
        if turned:
            assembly = assembly.transformed(up_to_z_matrix(up))
        name = Path(self.filepath).stem
        try:
            objects.build_assembly(context.scene, assembly, name)
        except Exception as e:
            self.report({"ERROR"}, f"Could not build the primitives ({type(e).__name__}: {e})")
            return {"CANCELLED"}
        note = f" (turned from the file's {up.upper()}-up to Z-up)" if turned else ""
        self.report({"INFO"}, f"Imported {count_text(len(assembly))} from {self.filepath}{note}")
        return {"FINISHED"}


def menu_export(self, context):
    self.layout.operator(EXPORT_SCENE_OT_primitive_anything_json.bl_idname, text="Primitive Assembly (.json)")


def menu_import(self, context):
    self.layout.operator(IMPORT_SCENE_OT_primitive_anything_json.bl_idname, text="Primitive Assembly (.json)")


classes = (EXPORT_SCENE_OT_primitive_anything_json, IMPORT_SCENE_OT_primitive_anything_json)
