"""Assemblies on disk: a versioned JSON format, and triangle meshes for viewers.

The JSON file holds the primitives in the input shape's own coordinates (not the model
frame).  Each primitive carries both its parameters and its full world matrix, so a reader
needs no knowledge of the Euler convention; the reader checks that the two agree.

    {
      "format": "primitive_anything.assembly",
      "version": 1,
      "rotation_mode": "XYZ",
      "metadata": {"source": "chair.obj", "up_axis": "y"},
      "primitives": [
        {
          "kind": "cuboid",
          "translation": [0.0, 0.0, 0.35],
          "rotation": [0.0, 0.0, 0.0],
          "scale": [0.4, 0.4, 0.05],
          "matrix": [[0.4, 0.0, 0.0, 0.0], [0.0, 0.4, 0.0, 0.0],
                     [0.0, 0.0, 0.05, 0.35], [0.0, 0.0, 0.0, 1.0]]
        }
      ]
    }

kind       "cuboid" | "cylinder" | "ellipsoid": the canonical shape filling [-1, 1]^3
           (cylinder axis z), i.e. Blender's cube (size 2), cylinder (radius 1, depth 2)
           and UV sphere (radius 1)
rotation   Euler angles in radians, Blender rotation_mode 'XYZ': R = Rz @ Ry @ Rx
scale      half-extents, > 0 (Blender object scale)
matrix     4x4 row-major, canonical shape -> world: T(translation) @ R @ diag(scale)
source,    (metadata, written by the command line) the input file's name and the up axis the
up_axis    model read it with; the primitives are in that file's own frame, so a reader that
           places them beside the mesh as Blender imported it turns them as Blender's importer
           turned the mesh: ``up_to_z_matrix(importer_up(source))`` (whatever up_axis was)

Mesh export (trimesh, imported inside the functions) writes .glb, .obj or .ply with one
vertex colour per kind.  A .glb keeps the primitives editable: one node per primitive,
named ``<name>_<index>_<kind>`` as in Blender, whose transform is the primitive's and whose
mesh is its kind's unit shape, stored once for all nodes of that kind (kilobytes for any
count); .obj and .ply hold one merged mesh.  Coordinates are written as they are (Z up, Blender's frame) unless
``up="Y"`` asks for glTF's Y-up convention: (x, y, z) -> (x, z, -y), the mapping Blender's
own glTF exporter applies.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .primitives import EULER_ORDER, KINDS, Assembly, compose_matrix

FORMAT = "primitive_anything.assembly"
VERSION = 1
ROTATION_MODE = EULER_ORDER
PRIMITIVE_KEYS = ("kind", "translation", "rotation", "scale", "matrix")
MATRIX_TOLERANCE = 1e-6  # allowed disagreement, relative to the matrix's largest entry
MESH_FORMATS = (".glb", ".obj", ".ply")
SECTIONS = 32  # Blender's default cylinder vertices and UV-sphere segments
# The custom properties that mark a Blender object as a primitive (blender/objects.py); a GLB
# node carries them as extras, which Blender's glTF importer turns into custom properties.
KIND_PROP, INDEX_PROP = "primitive_anything_kind", "primitive_anything_index"
KIND_COLORS = {  # RGBA, uint8: muted and distinguishable
    "cuboid": (90, 140, 200, 255),
    "cylinder": (230, 150, 60, 255),
    "ellipsoid": (110, 185, 110, 255),
}
# A file's up axis -> Blender's Z-up world, as proper rotations (columns: where the file's
# x, y, z go).  "y" is what Blender's glTF and OBJ importers do: (x, y, z) -> (x, -z, y).
UP_TO_Z = {
    "z": np.eye(3),
    "y": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "x": np.array([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]]),  # file x becomes world z
}


Y_UP_SUFFIXES = (".glb", ".gltf", ".obj")  # glTF by specification, OBJ by habit; PLY/STL/OFF are Z-up


def up_to_z_matrix(axis):
    """4x4 rotation from a file whose up axis is ``axis`` ("x", "y" or "z") to Z-up."""
    M = np.eye(4)
    M[:3, :3] = UP_TO_Z[axis]
    return M


def importer_up(path):
    """The up axis Blender's importers (and the command line by default) assume for a mesh file."""
    return "y" if Path(str(path)).suffix.lower() in Y_UP_SUFFIXES else "z"


Z_UP_TO_Y_UP = np.linalg.inv(up_to_z_matrix("y"))  # (x, y, z) -> (x, z, -y)


class AssemblyFormatError(ValueError):
    """A file or dict that is not a valid primitive assembly (one-line message)."""


# ---- dict <-> Assembly ------------------------------------------------------------------


def to_dict(assembly: Assembly, metadata=None) -> dict:
    """The JSON-ready dict of an assembly (plain lists and floats).

    assembly : Assembly, in the coordinates the file should use
    metadata : None or dict of JSON values, stored as is
    Raises AssemblyFormatError for what ``from_dict`` would reject (NaN, scale <= 0).
    """
    matrices = assembly.matrices()
    data = {
        "format": FORMAT,
        "version": VERSION,
        "rotation_mode": ROTATION_MODE,
        "metadata": {} if metadata is None else metadata,
        "primitives": [
            {
                "kind": KINDS[int(k)] if 0 <= int(k) < len(KINDS) else int(k),
                "translation": assembly.translation[i].tolist(),
                "rotation": assembly.rotation[i].tolist(),
                "scale": assembly.scale[i].tolist(),
                "matrix": matrices[i].tolist(),
            }
            for i, k in enumerate(assembly.kinds)
        ],
    }
    from_dict(data)  # never write what we could not read back
    return data


def from_dict(data):
    """Validate a parsed file and build its Assembly.

    data : dict, as produced by ``to_dict`` or ``json.load``
    returns (Assembly, metadata dict)
    Raises AssemblyFormatError naming the first problem found.
    """
    _check_header(data)
    items = data["primitives"]
    if not isinstance(items, list):
        raise AssemblyFormatError("'primitives' must be a list")
    rows = [_parse_primitive(item, i) for i, item in enumerate(items)]
    kinds = [r[0] for r in rows]
    t, r, s = (np.array([row[j] for row in rows], dtype=np.float64).reshape(-1, 3) for j in (1, 2, 3))
    return Assembly(kinds, t, r, s), data.get("metadata", {})


def _check_header(data):
    if not isinstance(data, dict):
        raise AssemblyFormatError(f"expected a JSON object at the top level, got {type(data).__name__}")
    if data.get("format") != FORMAT:
        raise AssemblyFormatError(f"not a primitive assembly: 'format' is {data.get('format')!r}, expected {FORMAT!r}")
    version = data.get("version")
    if version != VERSION or isinstance(version, bool):
        raise AssemblyFormatError(f"unsupported version {version!r}; this reader understands version {VERSION}")
    if data.get("rotation_mode") != ROTATION_MODE:
        raise AssemblyFormatError(f"'rotation_mode' is {data.get('rotation_mode')!r}, expected {ROTATION_MODE!r}")
    if "primitives" not in data:
        raise AssemblyFormatError("missing key 'primitives'")
    if not isinstance(data.get("metadata", {}), dict):
        raise AssemblyFormatError("'metadata' must be a JSON object")


def _parse_primitive(item, i):
    """One primitive dict -> (kind index, translation, rotation, scale), all checked."""
    where = f"primitive {i}"
    if not isinstance(item, dict):
        raise AssemblyFormatError(f"{where}: expected an object, got {type(item).__name__}")
    missing = [k for k in PRIMITIVE_KEYS if k not in item]
    if missing:
        raise AssemblyFormatError(f"{where}: missing key {missing[0]!r}")
    if item["kind"] not in KINDS:
        raise AssemblyFormatError(f"{where}: unknown kind {item['kind']!r}; expected one of {', '.join(KINDS)}")
    t = _numbers(item["translation"], 3, f"{where}: 'translation'")
    r = _numbers(item["rotation"], 3, f"{where}: 'rotation'")
    s = _numbers(item["scale"], 3, f"{where}: 'scale'")
    if min(s) <= 0:
        raise AssemblyFormatError(f"{where}: 'scale' must be positive (half-extents), got {s}")
    m = [_numbers(row, 4, f"{where}: 'matrix' row {j}") for j, row in enumerate(_rows(item["matrix"], where))]
    _check_matrix(np.array(m), compose_matrix(t, r, s), where)
    return KINDS.index(item["kind"]), t, r, s


def _numbers(value, n, what):
    """A list of n finite numbers (bools are not numbers here) -> list of float."""
    ok = isinstance(value, list) and len(value) == n
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok:
        raise AssemblyFormatError(f"{what} must be a list of {n} numbers, got {_short(value)}")
    if not all(math.isfinite(v) for v in value):
        raise AssemblyFormatError(f"{what} contains NaN or infinity: {_short(value)}")
    return [float(v) for v in value]


def _rows(matrix, where):
    if not (isinstance(matrix, list) and len(matrix) == 4):
        raise AssemblyFormatError(f"{where}: 'matrix' must be 4 rows of 4 numbers, got {_short(matrix)}")
    return matrix


def _check_matrix(given, expected, where):
    tolerance = MATRIX_TOLERANCE * max(1.0, float(np.abs(expected).max()))
    error = float(np.abs(given - expected).max())
    if error > tolerance:
        raise AssemblyFormatError(
            f"{where}: 'matrix' disagrees with translation/rotation/scale by {error:.3g} "
            f"(rotation_mode XYZ means R = Rz @ Ry @ Rx; the matrix is row-major)"
        )


def _short(value, limit=60):
    text = json.dumps(value) if _jsonable(value) else repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _jsonable(value):
    try:
        json.dumps(value)
        return True
    except (TypeError, ValueError):
        return False


# ---- Files ------------------------------------------------------------------------------


def write_json(path, assembly: Assembly, metadata=None):
    """Write an assembly as version-1 JSON (UTF-8, indented, no NaN).  path : str or Path."""
    data = to_dict(assembly, metadata)
    text = json.dumps(data, indent=2, allow_nan=False)
    Path(path).write_text(text + "\n", encoding="utf-8")


def read_json(path):
    """Read and validate an assembly file.

    path : str or Path
    returns (Assembly, metadata dict)
    Raises AssemblyFormatError (a ValueError) with the path and the first problem.
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise AssemblyFormatError(f"{path}: not valid JSON ({e.msg} at line {e.lineno})") from None
    except UnicodeDecodeError:
        raise AssemblyFormatError(f"{path}: not a UTF-8 text file") from None
    try:
        return from_dict(data)
    except AssemblyFormatError as e:
        raise AssemblyFormatError(f"{path}: {e}") from None


# ---- Meshes -----------------------------------------------------------------------------


def _templates(sections):
    """Canonical meshes filling [-1, 1]^3, by kind index: vertices (v, 3), faces (f, 3)."""
    import trimesh

    meshes = (
        trimesh.creation.box(extents=(2.0, 2.0, 2.0)),
        trimesh.creation.cylinder(radius=1.0, height=2.0, sections=sections),
        trimesh.creation.uv_sphere(radius=1.0, count=[max(3, sections // 2), sections]),
    )
    return [(np.asarray(m.vertices), np.asarray(m.faces)) for m in meshes]


def assembly_to_trimesh(assembly: Assembly, sections=SECTIONS):
    """One triangle mesh of all primitives, each coloured by kind.

    assembly : Assembly;  sections : int, segments around cylinders and spheres
    returns trimesh.Trimesh with vertex colours; empty for an empty assembly.  The
    primitives stay separate closed shells (no boolean union), outward-facing.
    """
    import trimesh

    templates = _templates(sections)
    matrices = assembly.matrices()
    vertices, faces, colors, offset = [], [], [], 0
    for kind, M in zip(assembly.kinds, matrices):
        v, f = templates[kind]
        vertices.append(v @ M[:3, :3].T + M[:3, 3])
        faces.append(f + offset)
        colors.append(np.tile(KIND_COLORS[KINDS[kind]], (len(v), 1)))
        offset += len(v)
    if not vertices:
        return trimesh.Trimesh()
    return trimesh.Trimesh(
        np.concatenate(vertices),
        np.concatenate(faces),
        vertex_colors=np.concatenate(colors).astype(np.uint8),
        process=False,
    )


def assembly_to_scene(assembly: Assembly, sections=SECTIONS, name="primitive", axes=None):
    """A trimesh.Scene of one node per primitive (``<name>_<index>_<kind>``), each placing its
    kind's unit mesh (filling [-1, 1]^3, kind-coloured, shared by every node of the kind) by
    the primitive's matrix.

    Each node's extras name its kind and index, so that Blender's importer makes objects that
    the add-on knows as primitives (Export, and never abstracted again).

    axes : None, or a 4x4 rotation into the file's axes (Z_UP_TO_Y_UP for glTF), applied to
        the meshes and, conjugated, to the nodes, as Blender's glTF exporter does; its importer
        then gives back each primitive's own matrix and Blender's unit shape.
    """
    import trimesh

    templates = _templates(sections)
    R = np.eye(4) if axes is None else np.asarray(axes, dtype=np.float64)
    scene = trimesh.Scene()
    for kind in sorted(set(int(k) for k in assembly.kinds)):
        v, f = templates[kind]
        colours = np.tile(KIND_COLORS[KINDS[kind]], (len(v), 1)).astype(np.uint8)
        scene.geometry[KINDS[kind]] = trimesh.Trimesh(v @ R[:3, :3].T, f, vertex_colors=colours, process=False)
    for i, (kind, M) in enumerate(zip(assembly.kinds, assembly.matrices())):
        kind_name = KINDS[int(kind)]
        scene.graph.update(frame_from=scene.graph.base_frame, frame_to=f"{name}_{i:02d}_{kind_name}",
                           matrix=R @ M @ R.T, geometry=kind_name, metadata={KIND_PROP: kind_name, INDEX_PROP: i})
    return scene


def export_mesh(path, assembly: Assembly, up=None, sections=SECTIONS, name=None):
    """Write the assembly as coloured triangles: .glb (a node per primitive), .obj or .ply
    (one merged mesh) by suffix.

    path : str or Path
    up : None or "Z" to write coordinates unchanged; "Y" to convert Blender's Z-up to
         glTF's Y-up, (x, y, z) -> (x, z, -y)
    name : the glTF nodes' first part (default: the file's stem)
    Raises ValueError for an unknown suffix, an unknown ``up`` or an empty assembly.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in MESH_FORMATS:
        raise ValueError(f"cannot write {suffix or 'a file without suffix'!r}; use one of {', '.join(MESH_FORMATS)}")
    if up not in (None, "Z", "Y"):
        raise ValueError(f"up must be None, 'Z' or 'Y', got {up!r}")
    if len(assembly) == 0:
        raise ValueError("the assembly is empty: nothing to export")
    if suffix == ".glb":
        scene = assembly_to_scene(assembly, sections, name or Path(path).stem, Z_UP_TO_Y_UP if up == "Y" else None)
        scene.export(str(path), file_type="glb")
        return
    mesh = assembly_to_trimesh(assembly, sections)
    if up == "Y":
        mesh.apply_transform(Z_UP_TO_Y_UP)
    mesh.export(str(path))
