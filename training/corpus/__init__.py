"""Training corpus: procedurally generated, human-like primitive assemblies.

    from training.corpus import make_sample, FAMILIES
    s = make_sample(seed=3, n_points=1024, max_primitives=144)
    s.tokens, s.points, s.normals, s.owner, s.family

Modules, one concern each: builders (part helpers, family registry), families_* (what gets
built), complexity (primitive counts, family picks), pose (orientation, frame), geometry
(buried parts), augment (point noise), sample (the pipeline), stream / generate (on-the-fly
samples, .npz shards), report (pictures, drawn with primitive_anything_addon.preview).
"""
from .catalog import FAMILIES, GROUPS
from .sample import Sample, make_object, make_sample

__all__ = ["FAMILIES", "GROUPS", "Sample", "make_object", "make_sample"]
