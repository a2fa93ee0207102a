"""Core Assembly -> Blender objects, and back.

Built with bpy.data and bmesh (no operators, no context): one collection per source,
one mesh object per primitive whose location / rotation_euler ('XYZ') / scale are the
primitive's translation / rotation / scale.  The canonical meshes equal Blender's own
primitive_cube_add(size=2), primitive_cylinder_add(radius=1, depth=2) and
primitive_uv_sphere_add(radius=1).
"""
import colorsys

import bmesh
import bpy
import numpy as np

from ..core.assembly_io import INDEX_PROP, KIND_PROP  # on each primitive: its kind ("cuboid"...) and index

SOURCE_PROP = "primitive_anything_source"  # on each result collection: the source object's name
SOURCE_OBJECT_PROP = "primitive_anything_source_object"  # and the object itself (survives a rename)
SETTINGS_PROP = "primitive_anything_settings"  # on each result collection: JSON of the settings used
PREFIX_PROP = "primitive_anything_prefix"  # on a result collection: the Name Prefix its primitives got

# Kind colours (linear RGBA): warm boxes, teal cylinders, violet spheres.
KIND_COLORS = (
    (0.80, 0.42, 0.16, 1.0),
    (0.10, 0.55, 0.58, 1.0),
    (0.50, 0.30, 0.72, 1.0),
)
CYLINDER_SEGMENTS = 32
SPHERE_SEGMENTS, SPHERE_RINGS = 32, 16


def kind_names():
    from ..core.primitives import KINDS

    return KINDS


def _canonical_bmesh(kind):
    bm = bmesh.new()
    if kind == 0:
        bmesh.ops.create_cube(bm, size=2.0)
    elif kind == 1:
        bmesh.ops.create_cone(bm, cap_ends=True, cap_tris=False, segments=CYLINDER_SEGMENTS,
                              radius1=1.0, radius2=1.0, depth=2.0)
    else:
        bmesh.ops.create_uvsphere(bm, u_segments=SPHERE_SEGMENTS, v_segments=SPHERE_RINGS, radius=1.0)
        for face in bm.faces:
            face.smooth = True
    return bm


class MeshFactory:
    """Makes a fresh mesh datablock of a canonical shape (each object gets its own, to edit)."""

    def __init__(self):
        self._bms = {}

    def new(self, kind, name):
        bm = self._bms.get(kind)
        if bm is None:
            bm = self._bms[kind] = _canonical_bmesh(kind)
        mesh = bpy.data.meshes.new(name)
        bm.to_mesh(mesh)
        return mesh

    def free(self):
        for bm in self._bms.values():
            bm.free()
        self._bms.clear()


def kind_material(kind):
    """The shared material of a kind, made once per file."""
    name = f"Primitive {kind_names()[kind].capitalize()}"
    mat = bpy.data.materials.get(name)
    if mat is not None:
        return mat
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = KIND_COLORS[kind]  # solid viewport, Workbench
    if mat.node_tree is None:  # Blender < 5 makes materials without nodes
        mat.use_nodes = True
    nodes = mat.node_tree.nodes
    bsdf = next((n for n in nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is not None:
        # Base colour from the object's colour: the kind's colour, or one per primitive.
        info = nodes.new("ShaderNodeObjectInfo")
        info.location = (bsdf.location.x - 250, bsdf.location.y)
        mat.node_tree.links.new(info.outputs["Color"], bsdf.inputs["Base Color"])
        bsdf.inputs["Roughness"].default_value = 0.6
    return mat


def primitive_colors(kinds, per_primitive):
    """(n, 4) RGBA object colours: the kind's colour, or well-spread hues per primitive."""
    if not per_primitive:
        return [KIND_COLORS[k] for k in kinds]
    golden = 0.618033988749895
    return [(*colorsys.hsv_to_rgb((0.07 + i * golden) % 1.0, 0.65, 0.85), 1.0) for i in range(len(kinds))]


def name_bytes():
    """How long a datablock name may be, in UTF-8 bytes: 63 before Blender 5.0, 255 since."""
    return 63 if bpy.app.version < (5, 0, 0) else 255


def primitive_name(source_name, index, kind, prefix=""):
    """<prefix><source>_<index>_<kind>, the head shortened (at a character) so that the tail
    always fits: Blender cuts a long name at its end, which would leave every primitive of a
    long-named source the same name, told apart only by .001, .002..."""
    tail = f"_{index:02d}_{kind_names()[kind]}"
    head = f"{prefix}{source_name}".encode()[:name_bytes() - len(tail.encode())]
    return head.decode("utf-8", "ignore") + tail


def can_parent(source):
    """False for path curves: Blender moves the children of such a curve along its path."""
    if source is None:
        return False
    return not (source.type == "CURVE" and getattr(source.data, "use_path", False))


def result_collections(source):
    """Collections made earlier for this source object (found by their tag, not by their name):
    the object they point at, or, made before they pointed at it, its name."""
    found = []
    for c in bpy.data.collections:
        target = c.get(SOURCE_OBJECT_PROP)
        if target == source or (target is None and SOURCE_PROP in c and c[SOURCE_PROP] == source.name):
            found.append(c)
    return found


def remove_collection(coll):
    """Delete a result collection's primitives (and their meshes), then the collection.

    Anything else the artist put in it survives: the collection is then kept, untagged.
    A primitive the artist also linked into another collection is theirs now: it is only
    unlinked from this one.
    """
    for obj in [o for o in coll.objects if is_primitive(o)]:
        if len(obj.users_collection) > 1:
            coll.objects.unlink(obj)
            continue
        mesh = obj.data
        bpy.data.objects.remove(obj)
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    if coll.objects or coll.children:
        for key in (SOURCE_PROP, SOURCE_OBJECT_PROP, SETTINGS_PROP, PREFIX_PROP):
            coll.pop(key, None)
    else:
        bpy.data.collections.remove(coll)


def _parent_collection(scene, source):
    """Where the result collection goes: beside the source, in the first of its collections in
    this scene that can take a child (not one linked from a library), else the scene's own."""
    if source is not None:
        for coll in source.users_collection:
            if coll.is_editable and (coll == scene.collection or coll in scene.collection.children_recursive):
                return coll
    return scene.collection


def build_assembly(scene, assembly, name, source=None, parent=False, color_per_primitive=False,
                   settings_json=None, prefix=""):
    """Create a collection called name holding one object per primitive; returns it.

    The primitives' world matrices are the assembly's, parented to source or not.
    Everything made is removed again if anything fails, so the file is left as it was.
    """
    created_objects, created_meshes, coll = [], [], None
    factory = MeshFactory()
    try:
        coll = bpy.data.collections.new(name)
        if source is not None:
            coll[SOURCE_PROP] = source.name
            coll[SOURCE_OBJECT_PROP] = source
        if settings_json is not None:
            coll[SETTINGS_PROP] = settings_json
        if prefix:
            coll[PREFIX_PROP] = prefix
        base = source.name if source is not None else name
        parent = parent and can_parent(source)
        parent_inverse = source.matrix_world.inverted_safe() if parent else None
        colors = primitive_colors(assembly.kinds, color_per_primitive)
        for i in range(len(assembly)):
            kind = int(assembly.kinds[i])
            obj_name = primitive_name(base, i, kind, prefix)
            mesh = factory.new(kind, obj_name)
            created_meshes.append(mesh)
            mesh.materials.append(kind_material(kind))
            obj = bpy.data.objects.new(obj_name, mesh)
            created_objects.append(obj)
            obj.rotation_mode = "XYZ"
            obj.location = assembly.translation[i]
            obj.rotation_euler = assembly.rotation[i]
            obj.scale = assembly.scale[i]
            obj.color = colors[i]
            obj[KIND_PROP] = kind_names()[kind]
            obj[INDEX_PROP] = i
            if parent_inverse is not None:
                obj.parent = source
                obj.matrix_parent_inverse = parent_inverse
            coll.objects.link(obj)
        _parent_collection(scene, source).children.link(coll)
    except Exception:
        for obj in created_objects:
            bpy.data.objects.remove(obj)
        for mesh in created_meshes:
            bpy.data.meshes.remove(mesh)
        if coll is not None:
            bpy.data.collections.remove(coll)
        raise
    finally:
        factory.free()
    return coll


def settle_names(coll, name):
    """Give a collection and its primitives their intended names once older ones are gone."""
    if bpy.data.collections.get(name) in (None, coll):
        coll.name = name
    base, prefix = coll.get(SOURCE_PROP, name), coll.get(PREFIX_PROP, "")
    for obj in coll.objects:
        if KIND_PROP in obj:
            obj.name = primitive_name(base, int(obj[INDEX_PROP]), kind_names().index(obj[KIND_PROP]), prefix)
            obj.data.name = obj.name


def is_primitive(obj):
    return obj is not None and obj.type == "MESH" and KIND_PROP in obj


def assembly_from_objects(objs):
    """Core Assembly of primitive objects, from their world matrices (edits included)."""
    from ..core.primitives import Assembly, decompose_matrix, kind_index

    objs = sorted(objs, key=lambda o: (o.get(INDEX_PROP, 0), o.name))
    if not objs:
        return Assembly()
    kinds = [kind_index(o[KIND_PROP]) for o in objs]
    M = np.array([np.array(o.matrix_world, dtype=np.float64) for o in objs])  # (n, 4, 4)
    t, r, s = decompose_matrix(M)
    return Assembly(kinds, t, r, s)
