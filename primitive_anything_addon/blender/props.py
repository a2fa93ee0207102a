"""Settings: one definition, used twice.

The scene holds the panel's settings (``scene.primitive_anything``); the abstract operator
carries the same properties, so a script can pass them (``seed=3``) and the Adjust Last
Operation panel can change them.  Values the caller did not set come from the scene.
Defaults and limits mirror core.pipeline.Settings (a test keeps them equal); they are not
imported from it so that registering the add-on stays free of NumPy work.
"""
import os

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

ADDON_PACKAGE = __package__.rsplit(".", 1)[0]  # bl_ext.<repo>.primitive_anything once installed
WEIGHTS_ENV = "PRIMITIVE_ANYTHING_WEIGHTS"  # model folder for headless runs without preferences

QUALITY_ITEMS = (
    ("fast", "Fast", "One pass of the model: about a second for a typical object"),
    ("best", "Best", "Several candidates per step, keep the one that covers the surface best (slower)"),
)


def setting_properties(options):
    """The sampling and output properties, as annotations.  options: bpy.props option set."""
    return {
        # Sampling.
        "n_points": IntProperty(
            name="Surface Points", default=4096, min=256, max=200_000, soft_max=16384, options=options,
            description="How many points are sampled on the surface to describe the shape to the model"),
        "seed": IntProperty(
            name="Seed", default=0, min=0, options=options,
            description="Random seed for the surface samples and the model's choices: same seed, same result"),
        "temperature": FloatProperty(
            name="Temperature", default=0.0, min=0.0, max=2.0, step=5, options=options,
            description="0 picks the most likely primitive at every step; higher values give varied results"),
        "top_k": IntProperty(
            name="Top-K", default=0, min=0, max=128, options=options,
            description="With temperature above 0, sample only among the K most likely bins (0: all)"),
        "top_p": FloatProperty(
            name="Top-P", default=1.0, min=0.01, max=1.0, options=options,
            description="With temperature above 0, sample only among the most likely bins that add up to P"),
        # Model.
        "max_primitives": IntProperty(
            name="Max Primitives", default=64, min=1, max=144, options=options,
            description="Stop after this many primitives even if the model would go on"),
        "quality": EnumProperty(
            name="Quality", items=QUALITY_ITEMS, default="fast", options=options,
            description="Speed against fidelity"),
        "attempts": IntProperty(
            name="Attempts", default=4, min=1, max=16, options=options,
            description="Let the model answer this many times (the first as set, the others sampled) "
                        "and keep the answer that fits the surface best"),
        "refine": BoolProperty(
            name="Refine", default=True, options=options,
            description="Fit each primitive's transform to the surface after the model has placed it "
                        "(and its kind, where another kind fits clearly better)"),
        "refine_strength": FloatProperty(
            name="Strength", default=1.0, min=0.0, max=1.0, subtype="FACTOR", options=options,
            description="How far refinement may move the primitives from the model's guess"),
        "detail": FloatProperty(
            name="Detail", default=0.75, min=0.0, max=1.0, subtype="FACTOR", options=options,
            description="Fewer, bigger blocks (0) or more, smaller parts (1): what a primitive must "
                        "add to the fit for refinement to keep it"),
        "symmetry": BoolProperty(
            name="Symmetry", default=True, options=options,
            description="Make the result mirror-symmetric where the input is"),
        "snap": BoolProperty(
            name="Close Gaps", default=True, options=options,
            description="Close small gaps between primitives that nearly touch"),
        "complete": BoolProperty(
            name="Fill Missed Parts", default=True, options=options,
            description="Add primitives where the surface is left uncovered, split one that spans several parts, and make one solid of plates that outline a part (needs Refine)"),
        # Output.
        "name_prefix": StringProperty(
            name="Name Prefix", default="", maxlen=32, options=options,
            description="Put this before the name of every primitive made, e.g. blk_ to find them "
                        "all in the outliner (empty: <source>_<index>_<kind>)"),
        "parent_to_source": BoolProperty(
            name="Parent to Source", default=True, options=options,
            description="Parent the primitives to the source object, keeping their world placement"),
        "hide_source": BoolProperty(
            name="Hide Source", default=False, options=options,
            description="Hide the source object in the viewport afterwards"),
        "color_per_primitive": BoolProperty(
            name="Colour per Primitive", default=False, options=options,
            description="Give every primitive its own object colour (else the colour of its kind)"),
        "replace_previous": BoolProperty(
            name="Replace Previous", default=True, options=options,
            description="Replace the primitives made earlier from the same source instead of adding more"),
    }


SETTING_NAMES = tuple(setting_properties(set()))
OUTPUT_NAMES = ("name_prefix", "parent_to_source", "hide_source", "color_per_primitive", "replace_previous")


class PRIMITIVE_ANYTHING_PG_settings(bpy.types.PropertyGroup):
    __annotations__ = setting_properties(set())


class PRIMITIVE_ANYTHING_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_PACKAGE

    weights_dir: StringProperty(
        name="Model Folder", subtype="DIR_PATH", default="",
        description="Folder with model.json and model.npz to use instead of the bundled model (empty: bundled)")
    work_in_background: BoolProperty(
        name="Work in the Background", default=True,
        description="Abstract in a worker thread so that Blender stays responsive (Esc cancels); "
                    "off: Blender waits until the result is there")

    def draw(self, context):
        self.layout.prop(self, "weights_dir")
        self.layout.prop(self, "work_in_background")


def weights_directory(context):
    """The model folder: the preferences', else $PRIMITIVE_ANYTHING_WEIGHTS, else None (bundled)."""
    addon = context.preferences.addons.get(ADDON_PACKAGE)
    path = addon.preferences.weights_dir if addon is not None and addon.preferences is not None else ""
    path = path or os.environ.get(WEIGHTS_ENV, "")
    return bpy.path.abspath(path) if path else None


def fill_unset(op, scene_settings):
    """Copy every property the caller did not set from the scene's settings into the operator."""
    for name in SETTING_NAMES:
        if not op.properties.is_property_set(name):
            setattr(op, name, getattr(scene_settings, name))


def core_settings(src):
    """The core pipeline's Settings from anything with the setting attributes (operator or group)."""
    from ..core.pipeline import Settings

    return Settings(
        n_points=src.n_points, seed=src.seed, temperature=src.temperature, top_k=src.top_k,
        top_p=src.top_p, max_primitives=src.max_primitives, quality=src.quality, attempts=src.attempts,
        refine=src.refine, refine_strength=src.refine_strength, detail=src.detail, symmetry=src.symmetry, snap=src.snap,
        complete=src.complete,
    )


def output_options(src):
    return {name: getattr(src, name) for name in OUTPUT_NAMES}


def settings_dict(src):
    """Plain dict of every setting, for metadata."""
    return {name: getattr(src, name) for name in SETTING_NAMES}


classes = (PRIMITIVE_ANYTHING_PG_settings, PRIMITIVE_ANYTHING_AP_preferences)


def register_props():
    bpy.types.Scene.primitive_anything = PointerProperty(type=PRIMITIVE_ANYTHING_PG_settings)


def unregister_props():
    del bpy.types.Scene.primitive_anything
