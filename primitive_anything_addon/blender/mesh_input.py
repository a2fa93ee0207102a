"""Blender object -> world-space triangles as NumPy arrays.

The geometry is the evaluated one (modifiers as displayed; curves, text, surfaces and
metaballs through their evaluated mesh; what the object instances, a linked collection
instance or Geometry Nodes instances, with it), read with ``foreach_get`` into float32/int32
buffers, never Python lists, so a million-face mesh costs tens of MB.  Meshes with more
than ``MAX_TRIANGLES`` triangles are reduced to a seeded uniform subset of them: the
core samples its points area-weighted over the triangles it gets, so a uniform subset
keeps the surface distribution (in expectation) at bounded cost.
"""
import numpy as np

from .objects import KIND_PROP

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
MAX_TRIANGLES = 500_000
MAX_COORDINATE = 1.0e8  # beyond this float32 editing breaks down (1e8 m: ~8 m steps)


class GeometryError(ValueError):
    """The object yields no usable geometry; a one-line message to follow "<name>: "."""


def is_collection_instance(obj):
    """An empty that shows a collection (Link > Instance Collections, an asset dragged in)."""
    return obj.type == "EMPTY" and obj.instance_type == "COLLECTION" and obj.instance_collection is not None


def has_geometry_type(obj):
    return obj is not None and (obj.type in GEOMETRY_TYPES or is_collection_instance(obj))


def _read_mesh(mesh):
    """(v, 3) float32 local vertices and (t, 3) int32 triangles of a mesh datablock."""
    nv = len(mesh.vertices)
    co = np.empty(nv * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    mesh.calc_loop_triangles()
    nt = len(mesh.loop_triangles)
    tris = np.empty(nt * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    return co.reshape(nv, 3), tris.reshape(nt, 3)


def _evaluated_triangles(evaluated, depsgraph=None):
    """(co, tris) of an evaluated object's own mesh (empty arrays when it has none)."""
    try:
        mesh = evaluated.to_mesh(preserve_all_data_layers=False, depsgraph=depsgraph)
    except RuntimeError as e:
        raise GeometryError(f"Blender could not make a mesh of it ({e})") from None
    try:
        if mesh is None:
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32)
        return _read_mesh(mesh)
    finally:
        evaluated.to_mesh_clear()


def _instanced_parts(obj, depsgraph):
    """[(co, tris, (k, 4, 4) world matrices)]: every surface that ``obj`` instances, as
    displayed, one entry per distinct mesh (a scatter of 10,000 copies is read once).

    Blender lists instances only while it walks the depsgraph's object_instances (every
    object in the view layer), so this runs only for objects that can make any.
    """
    copies = {}  # key -> (co, tris, [world matrix of each copy])
    for inst in depsgraph.object_instances:
        if not inst.is_instance or inst.parent is None or inst.parent.original != obj:
            continue
        part = inst.object
        if part.type not in GEOMETRY_TYPES or KIND_PROP in part.original:
            continue  # an earlier result made beside a source inside the collection is not its shape
        # copies of one mesh share its evaluated data; a curve's mesh depends on its object
        key = part.data.as_pointer() if part.type == "MESH" else ("object", part.as_pointer())
        if key not in copies:
            copies[key] = (*_evaluated_triangles(part), [])
        copies[key][2].append(np.array(inst.matrix_world, dtype=np.float64))
    return [(co, tris, np.array(Ms)) for co, tris, Ms in copies.values() if len(tris)]


def _may_instance(obj, evaluated):
    return evaluated.is_instancer or any(m.type == "NODES" for m in getattr(obj, "modifiers", ()))


def world_geometry(obj, depsgraph, seed=0, max_triangles=MAX_TRIANGLES):
    """World-space (v, 3) float64 vertices and (f, 3) int64 faces of obj as displayed,
    wound outward as the object's own faces are (also when its transform mirrors it).

    Raises GeometryError for objects without faces and for non-finite or huge coordinates.
    """
    if not has_geometry_type(obj):
        raise GeometryError(f"a {obj.type.lower()} object has no surface")
    evaluated = obj.evaluated_get(depsgraph)
    parts = []  # (local float32 vertices, int32 triangles, (k, 4, 4) world matrices of its copies)
    if obj.type in GEOMETRY_TYPES and (not evaluated.is_instancer or obj.show_instancer_for_viewport):
        co, tris = _evaluated_triangles(evaluated, depsgraph)
        if len(tris):
            parts.append((co, tris, np.array(evaluated.matrix_world, dtype=np.float64)[None]))
    if _may_instance(obj, evaluated):
        parts += _instanced_parts(obj, depsgraph)
    if not parts:
        hint = " (a curve or text needs Extrude or Bevel depth)" if obj.type in {"CURVE", "FONT"} else ""
        what = "its collection has no faces" if is_collection_instance(obj) else f"the object has no faces{hint}"
        raise GeometryError(what)
    total = sum(len(t) * len(Ms) for _, t, Ms in parts)
    keep = None
    if total > max_triangles:
        keep = np.sort(np.random.default_rng(seed).choice(total, size=max_triangles, replace=False))
    vertices, faces, start, offset = [], [], 0, 0
    for co, tris, Ms in parts:
        count, picked = len(tris) * len(Ms), None
        if keep is not None:  # this part's share of the seeded uniform subset of all triangles
            lo, hi = np.searchsorted(keep, [start, start + count])
            picked = keep[lo:hi] - start
        start += count
        if picked is not None and len(picked) == 0:
            continue
        world, part_faces = _place(co, tris, Ms, picked)
        vertices.append(world)
        faces.append(part_faces + offset)
        offset += len(world)
    return np.concatenate(vertices), np.concatenate(faces)


def _place(co, tris, Ms, picked=None):
    """World vertices (only those used) and faces of the triangles ``picked`` (indices into
    the copies' triangles in turn; None: all) of a mesh placed by each matrix of Ms."""
    n, t = len(co), len(tris)
    if len(Ms) == 1:  # an object's own mesh: as it is, int32, so that a million faces stay cheap
        copy = None
        corners = tris if picked is None else tris[picked]
    else:
        copy, tri = np.divmod(np.arange(t * len(Ms)) if picked is None else picked, t)
        corners = tris[tri].astype(np.int64) + copy[:, None] * n  # each copy has its own vertices
    used, inverse = np.unique(corners, return_inverse=True)
    at, vertex = (None, used) if copy is None else np.divmod(used, n)
    local = co[vertex].astype(np.float64)  # only the vertices the kept triangles use
    if not np.isfinite(local).all():
        raise GeometryError("the mesh has NaN or infinite coordinates")
    if copy is None:
        world = local @ Ms[0, :3, :3].T + Ms[0, :3, 3]
    else:
        world = np.einsum("vij,vj->vi", Ms[at, :3, :3], local) + Ms[at, :3, 3]
    if not np.isfinite(world).all() or np.abs(world).max() > MAX_COORDINATE:
        raise GeometryError(f"coordinates reach beyond {MAX_COORDINATE:.0e}; scale the object down")
    part_faces = inverse.reshape(-1, 3).astype(np.int64)
    # A mirroring transform (a scale of -1, as S X -1 gives) turns the faces inside out in
    # world space; Blender draws and renders them the same, so wind them back.
    mirrored = np.linalg.det(Ms[:, :3, :3]) < 0
    if copy is None:
        return world, (part_faces[:, ::-1] if mirrored[0] else part_faces)
    part_faces[mirrored[copy]] = part_faces[mirrored[copy]][:, ::-1]
    return world, part_faces
