"""Training corpus: procedurally generated, human-like primitive assemblies.

    from training.corpus import make_sample, FAMILIES
    s = make_sample(seed=3, n_points=1024, max_primitives=144)
    s.tokens, s.points, s.normals, s.owner, s.family

See DESIGN in sample.py (pipeline), complexity.py (counts), augment.py (point noise),
and the families_*.py modules (what gets built).
"""
from .catalog import FAMILIES, GROUPS
from .sample import Sample, make_object, make_sample

__all__ = ["FAMILIES", "GROUPS", "Sample", "make_object", "make_sample"]
