"""Blender object -> world-space triangles as NumPy arrays.

The geometry is the evaluated one (modifiers as displayed; curves, text, surfaces and
metaballs through their evaluated mesh), read with ``foreach_get`` into float32/int32
buffers, never Python lists, so a million-face mesh costs tens of MB.  Meshes with more
than ``MAX_TRIANGLES`` triangles are reduced to a seeded uniform subset of them: the
core samples its points area-weighted over the triangles it gets, so a uniform subset
keeps the surface distribution (in expectation) at bounded cost.
"""
import numpy as np

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
MAX_TRIANGLES = 500_000
MAX_COORDINATE = 1.0e8  # beyond this float32 editing breaks down (1e8 m: ~8 m steps)


class GeometryError(ValueError):
    """The object yields no usable geometry; a one-line message to follow "<name>: "."""


def has_geometry_type(obj):
    return obj is not None and obj.type in GEOMETRY_TYPES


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


def world_geometry(obj, depsgraph, seed=0, max_triangles=MAX_TRIANGLES):
    """World-space (v, 3) float64 vertices and (f, 3) int64 faces of obj as displayed,
    wound outward as the object's own faces are (also when its transform mirrors it).

    Raises GeometryError for objects without faces and for non-finite or huge coordinates.
    """
    if not has_geometry_type(obj):
        raise GeometryError(f"a {obj.type.lower()} object has no surface")
    evaluated = obj.evaluated_get(depsgraph)
    try:
        mesh = evaluated.to_mesh(preserve_all_data_layers=False, depsgraph=depsgraph)
    except RuntimeError as e:
        raise GeometryError(f"Blender could not make a mesh of it ({e})") from None
    try:
        if mesh is None:
            raise GeometryError("the object has no geometry")
        co, tris = _read_mesh(mesh)
    finally:
        evaluated.to_mesh_clear()
    if len(tris) == 0:
        hint = " (a curve or text needs Extrude or Bevel depth)" if obj.type in {"CURVE", "FONT"} else ""
        raise GeometryError(f"the object has no faces{hint}")
    if len(tris) > max_triangles:
        keep = np.random.default_rng(seed).choice(len(tris), size=max_triangles, replace=False)
        tris = tris[np.sort(keep)]
    used, faces = np.unique(tris, return_inverse=True)
    local = co[used].astype(np.float64)  # only the vertices the kept triangles use
    if not np.isfinite(local).all():
        raise GeometryError("the mesh has NaN or infinite coordinates")
    M = np.array(evaluated.matrix_world, dtype=np.float64)  # (4, 4)
    world = local @ M[:3, :3].T + M[:3, 3]
    if not np.isfinite(world).all() or np.abs(world).max() > MAX_COORDINATE:
        raise GeometryError(f"coordinates reach beyond {MAX_COORDINATE:.0e}; scale the object down")
    faces = faces.reshape(-1, 3).astype(np.int64)
    # A mirroring transform (a scale of -1, as S X -1 gives) turns the faces inside out in
    # world space; Blender draws and renders them the same, so wind them back.
    return world, (faces[:, ::-1] if np.linalg.det(M[:3, :3]) < 0 else faces)
