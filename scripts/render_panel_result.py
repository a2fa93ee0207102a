"""Render the pictures of docs/blender.md headless: each input beside its primitives, and a
drawing of the sidebar panel (a screenshot needs a window, which a headless Blender has not).

    .venv/bin/python scripts/render_panel_result.py                 # -> docs/images/*.png
    .venv/bin/python scripts/render_panel_result.py --weights DIR --out /tmp/images

Workbench renders (no GPU needed: Blender falls back to software OpenGL); the panel drawing
reads the registered properties, so it shows the real labels and defaults (needs Pillow).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import bpy
import numpy as np
from mathutils import Vector

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "blender_tests"))

WIDTH, HEIGHT = 560, 480  # per half
BACKGROUND = (0.97, 0.97, 0.98)


def register_addon():
    if not hasattr(bpy.types, "OBJECT_OT_primitive_anything_abstract"):
        import primitive_anything_addon

        primitive_anything_addon.register()


def subject_suzanne():
    bpy.ops.mesh.primitive_monkey_add(rotation=(0.0, 0.0, 0.0))
    obj = bpy.context.active_object
    mod = obj.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = 2
    return obj


def subject_chair():
    from helpers.scenes import make_chair

    obj = make_chair()
    obj.location = (0.0, 0.0, 0.0)
    return obj


SUBJECTS = {"suzanne": subject_suzanne, "chair": subject_chair}
# picture -> (subject, operator settings): Suzanne twice, because Detail decides most what an
# organic shape turns into (docs/blender.md, Detail)
PICTURES = {"suzanne": ("suzanne", {}), "suzanne_detail_low": ("suzanne", {"detail": 0.25}), "chair": ("chair", {})}


def setup_render(scene):
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.image_settings.file_format = "PNG"
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.show_cavity = True
    shading.show_shadows = True
    shading.show_object_outline = True
    world = bpy.data.worlds.new("Background")
    world.color = BACKGROUND
    scene.world = world


def frame_camera(scene, obj):
    """A three-quarter view that fits obj's evaluated bounding box."""
    dg = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(dg)
    corners = np.array([ev.matrix_world @ Vector(c) for c in ev.bound_box])
    centre = Vector(((corners.min(0) + corners.max(0)) / 2).tolist())
    radius = float(np.linalg.norm(corners.max(0) - corners.min(0))) / 2
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = 50
    cam = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(cam)
    direction = Vector((-0.4, -1.0, 0.35)).normalized()
    fov = 2 * math.atan(cam_data.sensor_width / (2 * cam_data.lens)) * min(1.0, HEIGHT / WIDTH)
    cam.location = centre + direction * (radius * 1.08 / math.sin(fov / 2))
    cam.rotation_euler = (-direction).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam


def render_to_array(scene, path):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(str(path), check_existing=False)
    w, h = img.size
    px = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    bpy.data.images.remove(img)
    return px.reshape(h, w, 4)


def save_array(pixels, path):
    h, w = pixels.shape[:2]
    img = bpy.data.images.new(Path(path).stem, w, h, alpha=True)
    img.pixels.foreach_set(pixels.ravel())
    img.filepath_raw = str(path)
    img.file_format = "PNG"
    img.save()
    bpy.data.images.remove(img)


def parse_settings(pairs):
    """['seed=3', 'refine=False'] -> {'seed': 3, 'refine': False} (Python literals)."""
    import ast

    out = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out


def render_subject(name, out_dir, tmp_dir, settings):
    """Render picture ``name`` of PICTURES (``settings`` over its own).  -> primitives made"""
    subject, own = PICTURES[name]
    settings = {**own, **settings}
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    setup_render(scene)
    source = SUBJECTS[subject]()
    frame_camera(scene, source)
    vl = bpy.context.view_layer
    for o in vl.objects:
        o.select_set(o == source)
    vl.objects.active = source
    with bpy.context.temp_override(selected_objects=[source], active_object=source):
        bpy.ops.object.primitive_anything_abstract(**settings)
    coll = next(c for c in bpy.data.collections if c.get("primitive_anything_source") == source.name)

    shading = scene.display.shading
    shading.color_type, shading.single_color = "SINGLE", (0.8, 0.8, 0.8)
    vl.layer_collection.children[coll.name].exclude = True
    left = render_to_array(scene, tmp_dir / f"{name}_input.png")
    vl.layer_collection.children[coll.name].exclude = False
    source.hide_render = True
    shading.color_type = "MATERIAL"
    right = render_to_array(scene, tmp_dir / f"{name}_result.png")
    gap = np.ones((HEIGHT, 16, 4), dtype=np.float32)
    gap[..., :3] = 1.0
    save_array(np.concatenate([left, gap, right], axis=1), out_dir / f"{name}.png")
    return len(coll.objects)


def draw_panel(path):
    """A drawing of View3D > Sidebar > Primitives from the registered properties."""
    try:
        from PIL import Image, ImageDraw, ImageFont
    except ImportError:
        print("Pillow is not installed: no panel drawing")
        return False
    from primitive_anything_addon.blender.props import OUTPUT_NAMES

    settings = bpy.context.scene.primitive_anything
    props = settings.bl_rna.properties
    sections = [
        ("Sampling", ["n_points", "seed", "temperature", "top_k", "top_p"]),
        ("Model", ["max_primitives", "quality", "attempts", "refine", "refine_strength", "detail", "symmetry", "snap", "complete"]),
        ("Output", list(OUTPUT_NAMES)),
    ]
    font_path = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"
    font = ImageFont.truetype(font_path, 13) if os.path.exists(font_path) else ImageFont.load_default()
    bold_path = font_path.replace("DejaVuSans.ttf", "DejaVuSans-Bold.ttf")
    bold = ImageFont.truetype(bold_path, 13) if os.path.exists(bold_path) else font
    row_h, width = 24, 340
    height = 96 + sum(row_h * (len(names) + 1) + 8 for _, names in sections) + 40
    img = Image.new("RGB", (width, height), (48, 48, 48))
    d = ImageDraw.Draw(img)
    d.rectangle([0, 0, width, 28], fill=(40, 40, 40))
    d.text((12, 7), "v  Primitive Anything", font=bold, fill=(230, 230, 230))
    d.rounded_rectangle([12, 38, width - 12, 62], radius=4, fill=(84, 84, 84))
    d.text((width // 2 - 70, 42), "Abstract to Primitives", font=font, fill=(240, 240, 240))
    d.text((14, 70), "1 object to abstract", font=font, fill=(170, 170, 170))
    y = 96
    for title, names in sections:
        d.rectangle([6, y, width - 6, y + row_h - 2], fill=(58, 58, 58))
        d.text((14, y + 4), f"v  {title}", font=bold, fill=(220, 220, 220))
        y += row_h
        for name in names:
            p = props[name]
            value = getattr(settings, name)
            if p.type == "BOOLEAN":
                box = [150, y + 5, 164, y + 19]
                d.rounded_rectangle(box, radius=3, fill=(71, 114, 179) if value else (84, 84, 84))
                if value:
                    d.line([153, y + 12, 157, y + 16, 162, y + 8], fill=(255, 255, 255), width=2)
                d.text((172, y + 5), p.name, font=font, fill=(220, 220, 220))
            else:
                if p.type == "ENUM":
                    text = next(i.name for i in p.enum_items if i.identifier == value)
                elif p.type == "FLOAT":
                    text = f"{value:.3f}"
                else:
                    text = str(value)
                label_w = d.textlength(p.name, font=font)
                d.text((140 - label_w, y + 5), p.name, font=font, fill=(200, 200, 200))
                d.rounded_rectangle([150, y + 3, width - 14, y + 21], radius=4, fill=(84, 84, 84))
                d.text((160, y + 5), text, font=font, fill=(235, 235, 235))
            y += row_h
        y += 8
    d.rectangle([6, y, width - 6, y + row_h - 2], fill=(58, 58, 58))
    d.text((14, y + 4), ">  Import / Export", font=bold, fill=(220, 220, 220))
    img.save(path)
    return True


def draw_running(path):
    """A drawing of the panel's top and the status bar while a click's work runs (background.py),
    its texts made by the add-on's own code for a job in the stage after completion."""
    try:
        from PIL import Image, ImageDraw, ImageFont
    except ImportError:
        return False
    from primitive_anything_addon.blender.background import Run
    from primitive_anything_addon.core.job import Job
    from primitive_anything_addon.core.pipeline import Settings

    job = Job([("Chair", np.zeros((3, 3)), np.zeros((1, 3), int))], Settings(), model=None)
    job._listen("scratch")
    run = Run(job, ["Chair"], finish=None)
    font_path = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"
    font = ImageFont.truetype(font_path, 13) if os.path.exists(font_path) else ImageFont.load_default()
    bold_path = font_path.replace("DejaVuSans.ttf", "DejaVuSans-Bold.ttf")
    bold = ImageFont.truetype(bold_path, 13) if os.path.exists(bold_path) else font
    width, status_w = 340, 620
    img = Image.new("RGB", (status_w, 190), (30, 30, 30))
    d = ImageDraw.Draw(img)
    d.rectangle([0, 0, width, 128], fill=(48, 48, 48))
    d.rectangle([0, 0, width, 28], fill=(40, 40, 40))
    d.text((12, 7), "v  Primitive Anything", font=bold, fill=(230, 230, 230))
    d.rounded_rectangle([12, 38, width - 12, 62], radius=4, fill=(66, 66, 66))  # greyed: one run at a time
    d.text((width // 2 - 70, 42), "Abstract to Primitives", font=font, fill=(140, 140, 140))
    bar = [12, 70, width - 12, 92]
    d.rounded_rectangle(bar, radius=4, fill=(84, 84, 84))
    d.rounded_rectangle([bar[0], bar[1], bar[0] + (bar[2] - bar[0]) * job.fraction, bar[3]], radius=4, fill=(71, 114, 179))
    d.text((bar[0] + 8, bar[1] + 4), run.progress_text(), font=font, fill=(240, 240, 240))
    d.text((34, 102), f"{job.subject()}: Esc to cancel", font=font, fill=(200, 200, 200))
    d.line([16, 104, 26, 114], fill=(200, 200, 200), width=2)
    d.line([16, 114, 26, 104], fill=(200, 200, 200), width=2)
    d.text((12, 140), "status bar:", font=font, fill=(150, 150, 150))
    d.rectangle([0, 160, status_w, 190], fill=(40, 40, 40))
    d.text((12, 168), run.status(), font=font, fill=(230, 230, 230))
    img.save(path)
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "images")
    ap.add_argument("--weights", help="model folder instead of the bundled model")
    ap.add_argument("--subjects", nargs="*", default=list(PICTURES), choices=list(PICTURES),
                    help="what to render (none: only the panel drawing)")
    ap.add_argument("--set", nargs="+", default=[], metavar="NAME=VALUE",
                    help="operator settings other than the defaults, e.g. seed=3 symmetry=False")
    args = ap.parse_args(argv)
    if args.weights:
        os.environ["PRIMITIVE_ANYTHING_WEIGHTS"] = str(Path(args.weights).resolve())
    args.out.mkdir(parents=True, exist_ok=True)
    tmp_dir = args.out / ".render_tmp"
    tmp_dir.mkdir(exist_ok=True)
    register_addon()
    for name in args.subjects:
        n = render_subject(name, args.out, tmp_dir, parse_settings(args.set))
        print(f"wrote {args.out / (name + '.png')} ({n} primitives)")
    for f in tmp_dir.iterdir():
        f.unlink()
    tmp_dir.rmdir()
    bpy.ops.wm.read_homefile(use_empty=True)
    if draw_panel(args.out / "panel.png"):
        print(f"wrote {args.out / 'panel.png'}")
    if draw_running(args.out / "panel_running.png"):
        print(f"wrote {args.out / 'panel_running.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
