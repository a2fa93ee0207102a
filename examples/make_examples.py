"""Build the bundled example meshes (made here, from scratch, with trimesh).

    .venv/bin/python examples/make_examples.py

chair.obj: a chair with rounded legs and a slatted back, written Y-up like most OBJ
exporters do (the CLI turns OBJ Y-up -> Z-up the way Blender's importer does).
"""
import os

import numpy as np
import trimesh

HERE = os.path.dirname(os.path.abspath(__file__))


def part(mesh, x=0.0, y=0.0, z=0.0):
    mesh.apply_translation([x, y, z])
    return mesh


def chair():
    """Z-up chair, metres: 0.45 x 0.45 seat at 0.45 m, backrest to 0.9 m."""
    parts = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            leg = trimesh.creation.capsule(height=0.42, radius=0.022, count=[12, 12])
            parts.append(part(leg, 0.19 * sx, 0.19 * sy, 0.22))
    seat = trimesh.creation.box(extents=[0.46, 0.46, 0.04])
    parts.append(part(seat, z=0.46))
    for sx in (-1, 1):
        post = trimesh.creation.cylinder(radius=0.02, height=0.44, sections=16)
        parts.append(part(post, 0.19 * sx, 0.2, 0.7))
    for k in range(3):
        slat = trimesh.creation.box(extents=[0.36, 0.025, 0.05])
        parts.append(part(slat, 0.0, 0.2, 0.6 + 0.11 * k))
    mesh = trimesh.util.concatenate(parts)
    return mesh


def to_y_up(mesh):
    # Z-up -> Y-up: (x, y, z) -> (x, z, -y), the inverse of Blender's OBJ import.
    R = np.eye(4)
    R[:3, :3] = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
    return mesh.apply_transform(R)


if __name__ == "__main__":
    path = os.path.join(HERE, "chair.obj")
    to_y_up(chair()).export(path)
    print(f"wrote {path}")
