"""Test assemblies shared by the refinement and completion tests (model frame)."""
import numpy as np

from primitive_anything_addon.core.fit import nearest
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.sampling import sample_union_surface


def lamp():
    """Cylinders and an ellipsoid, one of them tilted."""
    return Assembly([1, 1, 2, 0], [[0, 0, -0.55], [0, 0, -0.1], [0, 0, 0.45], [0.2, 0, 0.1]],
                    [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0.5, 0.3]],
                    [[0.3, 0.25, 0.04], [0.05, 0.05, 0.45], [0.3, 0.3, 0.2], [0.15, 0.05, 0.02]])


def comb(teeth=6, width=0.05):
    """A bar over a row of teeth: one box covers it roughly, seven boxes exactly.

    The teeth are wide enough that the one box adds little air: over thinner, sparser teeth
    (``width=0.03``) the volume the box adds outweighs even Detail 0's price, and every tooth is
    kept (test_volume.py), which is the point of weighing volume."""
    xs = np.linspace(-0.6, 0.6, teeth)
    t = [[0, 0, 0.3]] + [[x, 0, -0.1] for x in xs]
    s = [[0.7, 0.08, 0.06]] + [[width, 0.05, 0.35]] * teeth
    return Assembly([0] * (teeth + 1), t, np.zeros((teeth + 1, 3)), s)


def scattered(n=12, seed=1):
    """n random primitives of every kind, half of them tilted."""
    rng = np.random.default_rng(seed)
    rot = rng.normal(0, 0.4, (n, 3)) * (rng.random((n, 1)) < 0.5)
    return Assembly(rng.choice(3, n, p=[0.7, 0.2, 0.1]), rng.uniform(-0.55, 0.55, (n, 3)), rot,
                    rng.uniform(0.04, 0.2, (n, 3)))


def chamfer(a, ref, count=4000, seed=11):
    """Independent check: the metric's sampling (random, outer surface of the union)."""
    p, _, _ = sample_union_surface(a, count, seed)
    return nearest(ref, p)[1].mean() + nearest(p, ref)[1].mean()


def cloud(a, count=2048, seed=7):
    """Surface samples of the union and their normals: the input the post-processing tests feed in."""
    p, n, _ = sample_union_surface(a, count, seed)
    return p, n
