"""Household items: lamps, mugs, bottles, vases, buckets, monitors, speakers, keyboards ...

Turned objects (bottles, vases, buckets) are stacks of coaxial cylinders following a
profile, the way people block them out; the stack height follows ``budget``.
"""
from __future__ import annotations

import math

from .builders import Parts, family, fit, handle_bar

HALF_PI = math.pi / 2


def lathe(p: Parts, rng, profile, z0, z1, rings):
    """Coaxial cylinders approximating a radius profile r(f), f in [0, 1] from z0 to z1."""
    dz = (z1 - z0) / rings
    for i in range(rings):
        f = (i + 0.5) / rings
        p.cyl((0, 0, z0 + dz * (i + 0.5)), max(profile(f), 1e-3), dz)


@family("household", (3, 5), weight=3.0)
def lamp(rng, budget):
    u = rng.uniform
    p = Parts()
    style = rng.integers(3)
    if style == 0:  # table lamp: turned base and a drum shade
        h_base = u(0.2, 0.4)
        p.cyl((0, 0, 0.015), u(0.06, 0.1), 0.03)
        if rng.random() < 0.5:
            p.ball((0, 0, 0.03 + h_base * 0.4), (u(0.1, 0.18),) * 2 + (h_base * 0.8,))
        else:
            p.cyl((0, 0, 0.03 + h_base * 0.4), u(0.04, 0.08), h_base * 0.8)
        p.cyl((0, 0, h_base), 0.008, h_base * 0.5)
        r = u(0.12, 0.22)
        sh = u(0.15, 0.28)
        p.cyl((0, 0, h_base + sh * 0.4), r, sh)
    elif style == 1:  # floor lamp
        H = u(1.4, 1.8)
        p.cyl((0, 0, 0.015), u(0.12, 0.18), 0.03)
        p.cyl((0, 0, H / 2), 0.012, H)
        r = u(0.18, 0.25)
        p.cyl((0, 0, H), r, u(0.2, 0.3))
        if budget > 5:
            p.cyl((0, 0, H * 0.5), 0.02, 0.05)  # switch collar
    else:  # articulated desk lamp
        p.cyl((0, 0, 0.012), u(0.07, 0.1), 0.024)
        a1, a2 = u(0.3, 0.45), u(0.3, 0.42)
        tilt1, tilt2 = u(0.1, 0.5), u(0.9, 1.6)
        j1 = (0.0, a1 * math.sin(tilt1), 0.024 + a1 * math.cos(tilt1))
        j2 = (0.0, j1[1] - a2 * math.sin(tilt2), j1[2] + a2 * math.cos(tilt2))
        p.rod((0, 0, 0.024), j1, 0.015)
        p.rod(j1, j2, 0.015)
        if budget > 4:
            p.ball(j1, 0.03)
        p.cyl((0, j2[1] - 0.04, j2[2] - 0.05), u(0.05, 0.08), 0.12, (0.6, 0, 0))
    return p


@family("household", (2, 5), weight=2.0)
def mug(rng, budget):
    u = rng.uniform
    p = Parts()
    r, h = u(0.035, 0.05), u(0.08, 0.11)
    p.cyl((0, 0, h / 2), r, h)
    t, reach = u(0.007, 0.012), u(0.02, 0.035)
    if budget <= 3:
        p.box((r + reach / 2, 0, h / 2), (reach, t, h * 0.6))
        return p
    p.box((r + reach / 2 - t / 2, 0, h * 0.8), (reach + t, t, t))
    p.box((r + reach / 2 - t / 2, 0, h * 0.25), (reach + t, t, t))
    p.box((r + reach, 0, h * 0.525), (t, t, h * 0.55 + t))
    if budget > 5 and rng.random() < 0.4:
        p.cyl((0, 0, 0.004), r * 0.85, 0.008)  # foot ring
    return p


@family("household", (4, 14), weight=1.0)
def bottle(rng, budget):
    u = rng.uniform
    p = Parts()
    r, h = u(0.03, 0.05), u(0.15, 0.28)
    body = h * u(0.5, 0.7)
    p.cyl((0, 0, body / 2), r, body)
    neck_r = r * u(0.3, 0.45)
    shoulder = h * u(0.1, 0.25)
    rings = fit(budget, 4, 1, 1, 10)
    if rings == 1 and rng.random() < 0.5:
        p.ball((0, 0, body), (2 * r, 2 * r, 2 * shoulder))
    else:
        lathe(p, rng, lambda f: r + (neck_r - r) * f ** 1.5, body, body + shoulder, rings)
    neck = h - body - shoulder
    p.cyl((0, 0, body + shoulder + neck / 2), neck_r, neck)
    p.cyl((0, 0, h + 0.01), neck_r * 1.15, 0.02)  # cap
    if budget > 5 and rng.random() < 0.5:
        p.cyl((0, 0, body * 0.5), r * 1.01, body * 0.5)  # label
    return p


@family("household", (2, 24), weight=0.8)
def vase(rng, budget):
    u = rng.uniform
    p = Parts()
    h, r = u(0.2, 0.6), u(0.05, 0.15)
    belly, neck = u(0.3, 0.6), u(0.3, 0.7)
    if budget < 5 or rng.random() < 0.25:
        p.ball((0, 0, h * 0.4), (2 * r, 2 * r, h * 0.8))
        p.cyl((0, 0, h * 0.85), r * neck * 0.6, h * 0.3)
        return p
    rings = fit(budget, 0, 1, 3, 24)
    a, b = u(0.1, 0.3), u(-0.2, 0.2)

    def profile(f):  # a bulge at `belly`, narrowing to a neck, flaring at the lip
        return r * (a + (1 - a) * math.exp(-((f - belly) / 0.28) ** 2) + neck * 0.4 * max(0.0, f - 0.85) * 5 + b * f)

    lathe(p, rng, profile, 0.0, h, rings)
    return p


@family("household", (2, 20), weight=0.8)
def bucket(rng, budget):
    u = rng.uniform
    p = Parts()
    h, r0, r1 = u(0.25, 0.35), u(0.1, 0.13), u(0.13, 0.17)
    rings = fit(budget, 8, 1, 1, 8)
    lathe(p, rng, lambda f: r0 + (r1 - r0) * f, 0.0, h, rings)
    p.cyl((0, 0, h - 0.01), r1 + 0.006, 0.02)  # rim
    if budget > 3:
        with p.mirror(0):
            p.box((r1 + 0.005, 0, h - 0.04), (0.012, 0.03, 0.04))  # ears
        arc = fit(budget, rings + 3, 1, 3, 9)
        pts = [(-r1 * math.cos(math.pi * k / arc), 0.0, h - 0.04 + r1 * 0.9 * math.sin(math.pi * k / arc)) for k in range(arc + 1)]
        for a, b in zip(pts[:-1], pts[1:]):
            p.rod(a, b, 0.006)
    return p


@family("household", (3, 6), weight=2.0)
def monitor(rng, budget):
    u = rng.uniform
    p = Parts()
    w = u(0.45, 0.8)
    hgt = w * u(0.45, 0.62)
    z = u(0.12, 0.2) + hgt / 2
    thick = u(0.015, 0.05)
    p.box((0, 0, z), (w, thick, hgt))
    p.box((0, 0.0, 0.01), (u(0.18, 0.3), u(0.15, 0.22), 0.02))  # foot
    p.box((0, 0.06, (z - 0.02) / 2 + 0.01), (0.05, 0.03, z - 0.02))  # neck
    if budget > 4:
        p.box((0, thick / 2 + 0.02, z), (w * 0.4, 0.04, hgt * 0.4))  # back housing
        if rng.random() < 0.5:
            p.box((0, -thick / 2 - 0.002, z), (w - 0.02, 0.004, hgt - 0.02))  # glass
    if budget > 6 and rng.random() < 0.5:
        p.box((0, -0.25, 0.012), (0.44, 0.14, 0.024))  # keyboard slab in front
    return p


@family("household", (2, 10), weight=1.0)
def speaker(rng, budget):
    u = rng.uniform
    p = Parts()
    w, d, h = u(0.15, 0.35), u(0.18, 0.35), u(0.25, 1.1)
    feet = 0.0 if rng.random() < 0.5 else 0.02
    p.box((0, 0, feet + h / 2), (w, d, h))
    drivers = fit(budget, 2, 1, 1, max(1, int(h / (0.9 * w)) + 1))
    z = feet + h - w * 0.35
    for i in range(drivers):
        rad = w * (0.18 if i == 0 else 0.38)
        z -= rad * (1.0 if i == 0 else 1.2)
        if z - rad < feet:
            break
        p.cyl((0, -d / 2 - 0.005, z), rad, 0.01, (HALF_PI, 0, 0))
        z -= rad + 0.03
    if feet:
        with p.mirror(0), p.mirror(1):
            p.cyl((w / 2 - 0.03, d / 2 - 0.03, feet / 2), 0.015, feet)
    return p


@family("household", (2, 133), weight=1.0)
def keyboard(rng, budget):
    """A computer keyboard, or a laptop when the lid is up; keys fill the budget."""
    u = rng.uniform
    p = Parts()
    laptop = rng.random() < 0.4
    w, d = (u(0.3, 0.38), u(0.21, 0.26)) if laptop else (u(0.36, 0.46), u(0.12, 0.16))
    t = u(0.012, 0.02)
    p.box((0, 0, t / 2), (w, d, t))
    if laptop:
        ang = u(0.15, 0.5)
        lid = d * 0.95
        p.box((0, d / 2 + lid / 2 * math.sin(ang), t + lid / 2 * math.cos(ang)), (w, 0.006, lid), (-ang, 0, 0))
        if rng.random() < 0.5:
            p.box((0, -d * 0.3, t + 0.001), (w * 0.3, d * 0.25, 0.002))  # trackpad
    keys = max(1, budget - len(p))
    rows = max(1, min(6, int(round(math.sqrt(keys / 3.5)))))
    cols = max(1, keys // rows)
    key_area_d = d * (0.55 if laptop else 0.85)
    y0 = (d / 2 - key_area_d) if laptop else -key_area_d / 2
    pitch_x, pitch_y = (w * 0.94) / cols, key_area_d / rows
    for r in range(rows):
        n = cols if r < rows - 1 else max(1, cols - 4)
        span = pitch_x * n
        for c in range(n):
            x = -span / 2 + pitch_x * (c + 0.5)
            wid = pitch_x * 0.82 * (5 if (r == rows - 1 and c == n // 2 and n > 6) else 1)
            if r == rows - 1 and n > 6 and abs(c - n // 2) in (1, 2):
                continue  # the space bar covers its neighbours
            p.box((x, y0 + pitch_y * (r + 0.5), t + 0.004), (wid, pitch_y * 0.82, 0.008))
    return p


@family("household", (3, 9), weight=1.2)
def fridge(rng, budget):
    u = rng.uniform
    p = Parts()
    w, d, h = u(0.55, 0.9), u(0.6, 0.75), u(0.85, 2.0)
    p.box((0, 0, h / 2 + 0.02), (w, d, h))
    doors = 1 if h < 1.2 else 2
    split = h * u(0.55, 0.7) if doors == 2 else 0.0
    side = 1 if rng.random() < 0.5 else -1
    for i in range(doors):
        z0 = 0.02 + (0 if i == 0 else split) + 0.005
        z1 = 0.02 + (split if (i == 0 and doors == 2) else h) - 0.005
        p.box((0, -d / 2 - 0.025, (z0 + z1) / 2), (w - 0.01, 0.05, z1 - z0))
        handle_bar(p, (side * (w / 2 - 0.05), -d / 2 - 0.05, (z0 + z1) / 2 + (0.1 if i == 0 else -0.2) * (doors == 2)), min(0.3, (z1 - z0) * 0.5), 0.02, axis=2)
    if budget > 6:
        with p.mirror(0), p.mirror(1):
            p.cyl((w / 2 - 0.05, d / 2 - 0.05, 0.01), 0.02, 0.02)
    return p
