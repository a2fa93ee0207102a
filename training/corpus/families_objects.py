"""Tools, weapons, musical instruments, trees and plants.

Long thin objects (hammers, swords, guitars) lie along z standing up, as if hung on a
wall; the pose step turns every object anyway.
"""
from __future__ import annotations

import math

from primitive_anything_addon.core.primitives import CUBOID, ELLIPSOID

from .builders import Parts, family, fit

HALF_PI = math.pi / 2


@family("tool", (2, 5), weight=1.5)
def hammer(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(0.25, 0.45)
    p.column((0, 0, L / 2), u(0.012, 0.018), L, rng.random() < 0.6)  # shaft
    head = u(0.09, 0.16)
    hw = u(0.025, 0.04)
    if rng.random() < 0.5:
        p.box((0, 0, L + hw / 2 - 0.01), (head, hw, hw))
    else:
        p.cyl((head * 0.15, 0, L + hw / 2 - 0.01), hw / 2, head * 0.7, (0, HALF_PI, 0))
        p.box((-head * 0.35, 0, L + hw / 2 - 0.01), (head * 0.35, hw * 0.6, hw * 0.8))  # claw
    if budget > 3:
        p.cyl((0, 0, L * 0.15), 0.02, L * 0.3)  # grip
    if budget > 4:
        p.cyl((0, 0, L + hw - 0.005), 0.006, 0.01)  # wedge
    return p


@family("tool", (3, 5), weight=1.5)
def axe(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(0.4, 0.9)
    p.box((0, 0, L / 2), (0.035, 0.025, L))
    bl = u(0.1, 0.18)
    p.box((bl / 2, 0, L - 0.06), (bl, 0.012, u(0.08, 0.14)))
    p.box((0, 0, L - 0.06), (0.05, 0.04, 0.07))  # eye
    if budget > 3 or rng.random() < 0.5:
        p.box((bl, 0, L - 0.06), (0.02, 0.008, u(0.12, 0.2)))  # edge, flaring
    if budget > 5 and rng.random() < 0.4:
        p.box((-0.05, 0, L - 0.06), (0.06, 0.02, 0.04))  # back spike
    return p


@family("tool", (3, 6), weight=1.2)
def shovel(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(0.9, 1.3)
    p.cyl((0, 0, L / 2 + 0.3), 0.018, L)
    p.box((0, 0, 0.15), (u(0.2, 0.28), 0.015, 0.3), (u(0.0, 0.2), 0, 0))
    p.cyl((0, 0, 0.32), 0.022, 0.06)  # socket
    grip = rng.random() < 0.6
    if grip:
        p.box((0, 0, L + 0.37), (0.14, 0.03, 0.03))
        with p.mirror(0):
            p.rod((0.015, 0, L + 0.28), (0.07, 0, L + 0.37), 0.02)
    elif budget > 3:
        p.ball((0, 0, L + 0.3), 0.05)
    return p


@family("tool", (3, 5), weight=1.2)
def wrench(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(0.12, 0.35)
    t = L * 0.05
    p.box((0, 0, L / 2), (L * 0.09, t, L))
    jaw = L * 0.22
    with p.mirror(0):
        p.box((jaw * 0.4, 0, L + jaw * 0.35), (jaw * 0.3, t, jaw * 0.7), (0, u(-0.2, 0.0), 0))
    if budget > 3:
        p.cyl((0, 0, 0), L * 0.09, t, (HALF_PI, 0, 0))  # ring end
    if budget > 5:
        p.box((0, 0, L + 0.01), (jaw * 0.5, t * 1.1, jaw * 0.15))
    return p


@family("weapon", (3, 7), weight=1.5)
def sword(rng, budget):
    u = rng.uniform
    p = Parts()
    blade, w = u(0.5, 1.0), u(0.03, 0.06)
    grip = u(0.1, 0.25)
    p.cyl((0, 0, grip / 2), 0.015, grip)
    guard = u(0.1, 0.25)
    p.box((0, 0, grip + 0.01), (guard, 0.03, 0.025))
    p.box((0, 0, grip + 0.02 + blade / 2), (w, 0.008, blade))
    if budget > 3:
        p.box((0, 0, grip + 0.02 + blade + w * 0.3), (w * 0.5, 0.006, w * 0.6), (0, math.pi / 4, 0))  # tip
    if budget > 4:
        p.ball((0, 0, -0.015), 0.04)  # pommel
    if budget > 6:
        with p.mirror(0):
            p.ball((guard / 2, 0, grip + 0.01), 0.03)
    return p


@family("weapon", (3, 19), weight=0.8)
def shield(rng, budget):
    u = rng.uniform
    p = Parts()
    r = u(0.25, 0.45)
    if rng.random() < 0.5:
        p.cyl((0, 0, r), r, 0.03, (HALF_PI, 0, 0))
        p.cyl((0, -0.02, r), r * 0.25, 0.03, (HALF_PI, 0, 0))  # boss
        p.ball((0, -0.03, r), r * 0.3)
    else:
        p.box((0, 0, r), (1.6 * r, 0.03, 2 * r))
        p.box((0, -0.02, r), (0.12 * r, 0.02, 1.9 * r))
        p.box((0, -0.02, r * 1.2), (1.5 * r, 0.02, 0.12 * r))
    n = fit(budget, len(p), 1, 0, 16)
    for k in range(n):  # rivets around the rim
        a = 2 * math.pi * k / max(n, 1)
        p.ball((0.85 * r * math.cos(a), -0.02, r + 0.85 * r * math.sin(a)), 0.03)
    return p


@family("instrument", (4, 32), weight=1.0)
def guitar(rng, budget):
    u = rng.uniform
    p = Parts()
    body = u(0.4, 0.5)
    t = u(0.05, 0.1)
    p.cyl((0, 0, body * 0.3), body * 0.4, t, (HALF_PI, 0, 0))  # lower bout
    p.cyl((0, 0, body * 0.72), body * 0.32, t, (HALF_PI, 0, 0))  # upper bout
    neck = u(0.42, 0.5)
    p.box((0, 0, body + neck / 2), (0.05, 0.025, neck))
    p.box((0, 0, body + neck + 0.09), (0.08, 0.02, 0.18))  # head
    if budget > 5:
        p.cyl((0, -t / 2, body * 0.6), body * 0.09, 0.004, (HALF_PI, 0, 0))  # sound hole
        p.box((0, -t / 2 - 0.005, body * 0.22), (0.12, 0.01, 0.025))  # bridge
    frets = fit(budget, len(p) + 6, 1, 0, 20)
    for i in range(frets):
        z = body + neck * (1 - 0.5 ** ((i + 1) / 12 * 2.2))
        p.box((0, -0.014, z), (0.052, 0.004, 0.003))
    if len(p) + 6 <= budget:
        with p.mirror(0):
            for k in range(3):
                p.cyl((0.05, 0, body + neck + 0.04 + 0.05 * k), 0.008, 0.03, (0, HALF_PI, 0))  # tuners
    return p


@family("instrument", (7, 97), weight=1.2)
def piano(rng, budget):
    u = rng.uniform
    p = Parts()
    upright = rng.random() < 0.6
    W = u(1.3, 1.6)
    key_z = 0.72
    if upright:
        H, D = u(1.1, 1.35), u(0.55, 0.65)
        p.box((0, D * 0.25, H / 2), (W, D * 0.5, H))
        p.box((0, -D * 0.12, key_z - 0.05), (W, D * 0.26, 0.1))  # key bed
        with p.mirror(0):
            p.box((W / 2 - 0.03, -D * 0.12, key_z / 2), (0.06, 0.06, key_z))  # legs
    else:
        L = u(1.5, 2.7)
        p.box((0, L / 2 - 0.3, 0.92), (W, L, 0.3))
        p.box((0, L / 2 - 0.3, 1.05), (W * 0.98, L * 0.98, 0.02), (-0.4, 0, 0))  # open lid
        for x, y in ((W / 2 - 0.1, -0.15), (-W / 2 + 0.1, -0.15), (0, L - 0.45)):
            p.box((x, y, 0.385), (0.1, 0.1, 0.77))
        p.box((0, -0.3 - 0.12, key_z - 0.02), (W, 0.25, 0.06))
    p.box((0, -0.4 if not upright else -0.5, 0.48), (0.55, 0.3, 0.04))  # bench top
    with p.mirror(0):
        p.box((0.24, -0.4 if not upright else -0.5, 0.23), (0.04, 0.25, 0.46))
    left = budget - len(p)
    white = max(0, min(52, int(round(left * 0.6))))
    black = max(0, min(36, left - white))
    if white:
        pitch = W * 0.92 / white
        for i in range(white):
            p.box((-W * 0.46 + pitch * (i + 0.5), -0.1 - (0.12 if not upright else 0.05), key_z + 0.01), (pitch * 0.9, 0.15, 0.02))
        for i in range(black):
            j = int(i * (white - 1) / max(black, 1))
            p.box((-W * 0.46 + pitch * (j + 1), -0.07 - (0.12 if not upright else 0.05), key_z + 0.03), (pitch * 0.5, 0.09, 0.02))
    return p


@family("instrument", (4, 27), weight=0.6)
def drum_kit(rng, budget):
    u = rng.uniform
    p = Parts()
    bass = u(0.25, 0.35)
    p.cyl((0, 0, bass), bass, u(0.35, 0.5), (HALF_PI, 0, 0))
    drums = fit(budget, 1, 3, 1, 6)
    for k in range(drums):
        a = math.pi * (0.15 + 0.7 * k / max(drums - 1, 1)) + math.pi
        r = u(0.12, 0.2)
        x, y = 0.6 * math.cos(a), 0.6 * math.sin(a)
        h = u(0.5, 0.7)
        p.cyl((x, y, h), r, u(0.12, 0.3))
        p.cyl((x, y, h / 2), 0.012, h)  # stand
        if rng.random() < 0.5:
            p.cyl((x, y, 0.01), 0.15, 0.02)  # stand foot
        else:
            with p.mirror(0, x):
                p.rod((x, y, h * 0.3), (x + 0.15, y, 0.0), 0.015)
    if len(p) + 2 <= budget:  # a cymbal
        p.cyl((0.5, 0.3, 0.65), 0.011, 1.3)
        p.cyl((0.5, 0.3, 1.31), 0.22, 0.01, (0.2, 0, 0))
    return p


def foliage(p: Parts, rng, center, radius, count, kind):
    """A crown of ``count`` overlapping blobs (ellipsoids, or cubes for a low-poly tree)."""
    u = rng.uniform
    for i in range(count):
        if i == 0:
            c, s = center, radius * 1.4
        else:
            d = rng.normal(size=3)
            d /= math.sqrt(float((d * d).sum())) + 1e-9
            c = (center[0] + d[0] * radius * 0.6, center[1] + d[1] * radius * 0.6, center[2] + d[2] * radius * 0.45)
            s = radius * u(0.6, 1.0)
        if kind == ELLIPSOID:
            p.ball(c, (s, s, s * u(0.7, 1.0)))
        else:
            p.box(c, (s, s, s * u(0.6, 1.0)), (0, 0, u(0, HALF_PI)))


@family("plant", (2, 133), weight=1.8)
def tree(rng, budget):
    u = rng.uniform
    p = Parts()
    H = u(3.0, 20.0)
    trunk_r = H * u(0.02, 0.04)
    style = rng.integers(3)
    kind = ELLIPSOID if rng.random() < 0.35 else CUBOID
    if style == 0:  # conifer: stacked tiers
        trunk = H * 0.25
        p.cyl((0, 0, trunk / 2), trunk_r, trunk)
        tiers = fit(budget, 1, 1, 1, 12)
        for i in range(tiers):
            f = i / tiers
            r = H * 0.25 * (1 - f * 0.85)
            zz = trunk + (H - trunk) * (i + 0.5) / tiers
            p.column((0, 0, zz), r, (H - trunk) / tiers * 1.2, rng.random() < 0.6, (0, 0, u(0, HALF_PI)))
        return p
    trunk = H * u(0.35, 0.55)
    p.cyl((0, 0, trunk / 2), trunk_r, trunk)
    if style == 1 or budget < 12:  # one crown
        foliage(p, rng, (0, 0, trunk + H * 0.2), H * u(0.2, 0.3), fit(budget, 1, 1, 1, 30), kind)
        return p
    branches = fit(budget, 1, 1 + 3, 2, 12)  # branching tree: limbs each ending in a crown
    per = max(1, (budget - 1 - branches) // branches)
    for k in range(branches):
        a = 2 * math.pi * k / branches + u(0, 0.5)
        z0 = trunk * u(0.6, 1.0)
        reach = H * u(0.15, 0.3)
        tip = (reach * math.cos(a), reach * math.sin(a), z0 + H * u(0.1, 0.3))
        p.rod((0, 0, z0), tip, trunk_r * 1.2)
        foliage(p, rng, tip, H * u(0.08, 0.14), per, kind)
    return p


@family("plant", (3, 27), weight=1.2)
def potted_plant(rng, budget):
    u = rng.uniform
    p = Parts()
    r, h = u(0.08, 0.25), u(0.12, 0.4)
    p.column((0, 0, h / 2), r, h, rng.random() < 0.7)  # pot
    if rng.random() < 0.5:
        p.cyl((0, 0, h - 0.02), r * 1.08, 0.04)  # rim
    p.cyl((0, 0, h - 0.005), r * 0.92, 0.02)  # soil
    leaves = fit(budget, len(p), 1, 1, 24)
    stem = h * u(0.5, 1.5)
    flat = rng.random() < 0.65
    for k in range(leaves):
        a = 2 * math.pi * k / leaves + u(0, 0.3)
        lean = u(0.2, 1.0)
        ln = stem * u(0.6, 1.0)
        tip = (ln * math.sin(lean) * math.cos(a), ln * math.sin(lean) * math.sin(a), h + ln * math.cos(lean))
        if flat:
            p.rod((0, 0, h), tip, r * 0.35, CUBOID, depth=0.01 * (1 + r * 5))
        else:
            p.rod((0, 0, h), tip, r * 0.3 * u(0.3, 1.0), ELLIPSOID)
    return p


@family("plant", (1, 15), weight=1.0)
def cactus(rng, budget):
    u = rng.uniform
    p = Parts()
    H = u(0.3, 3.0)
    r = H * u(0.08, 0.14)
    p.cyl((0, 0, H / 2), r, H)
    if budget > 1:
        p.ball((0, 0, H), 2 * r * 0.98)
    arms = fit(budget, 2, 3, 0, 4)
    for k in range(arms):
        a = math.pi * k + u(-0.4, 0.4) + (HALF_PI if k >= 2 else 0)
        z = H * u(0.3, 0.7)
        out = r * u(1.8, 2.6)
        up = H * u(0.15, 0.35)
        c, s = math.cos(a), math.sin(a)
        p.rod((c * r * 0.5, s * r * 0.5, z), (c * out, s * out, z), r * 0.9)
        p.cyl((c * out, s * out, z + up / 2), r * 0.45, up)
        p.ball((c * out, s * out, z + up), r * 0.88)
    if rng.random() < 0.5 and budget > len(p):
        p.cyl((0, 0, 0.05), r * 1.6, 0.1)  # pot
    return p
