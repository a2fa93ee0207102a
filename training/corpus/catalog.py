"""Importing this module registers every family in ``builders.FAMILIES``.

One import per module of families; a new module of families is added here and nowhere else.
"""
from . import (  # noqa: F401
    families_characters,
    families_furniture,
    families_household,
    families_objects,
    families_random,
    families_structures,
    families_vehicles,
)
from .builders import FAMILIES

GROUPS = sorted({f.group for f in FAMILIES.values()})
