"""Vehicles: cars, trucks, buses, trains, planes, helicopters, boats, rockets, bicycles.

Vehicles are built along +x (nose at +x), left-right symmetric about y = 0, wheels on
the ground.  ``budget`` buys windows, wagons, spokes and the like.
"""
from __future__ import annotations

import math

from .builders import Parts, family, fit

HALF_PI = math.pi / 2


def axle_wheels(p: Parts, x, half_track, radius, width):
    """A left/right pair of wheels at x (axles along y)."""
    with p.mirror(1):
        p.cyl((x, half_track, radius), radius, width, (HALF_PI, 0, 0))


def side_windows(p: Parts, x0, x1, z, height, half_width, count, gap=0.08):
    """``count`` thin window panes along each side between x0 and x1."""
    if count <= 0:
        return
    pitch = (x1 - x0) / count
    with p.mirror(1):
        for i in range(count):
            p.box((x0 + pitch * (i + 0.5), half_width + 0.005, z), (pitch - gap, 0.01, height))


def ring_xz(p: Parts, center, radius, tube, segments):
    """A ring in the xz plane (a rim, axle along y) from tangential boxes.

    Segment k sits at angle a; Ry(-(a + 90 deg)) turns the box's long x axis along the
    tangent (-sin a, 0, cos a).
    """
    seg = 2 * radius * math.tan(math.pi / segments) + tube * 0.5
    for k in range(segments):
        a = 2 * math.pi * k / segments
        c = (center[0] + radius * math.cos(a), center[1], center[2] + radius * math.sin(a))
        p.box(c, (seg, tube, tube), (0, -(a + HALF_PI), 0))


@family("vehicle", (6, 23), weight=2.0)
def car(rng, budget):
    u = rng.uniform
    p = Parts()
    L, W = u(3.6, 4.9), u(1.65, 1.9)
    r = u(0.3, 0.36)
    clear = u(0.12, 0.2)
    body_h = u(0.55, 0.75)
    z0 = clear + body_h / 2 + 0.1
    p.box((0, 0, z0), (L, W, body_h))
    cab_l = L * u(0.4, 0.55)
    cab_h = u(0.4, 0.55)
    cab_x = -L * u(0.0, 0.12)
    p.box((cab_x, 0, z0 + body_h / 2 + cab_h / 2), (cab_l, W * 0.9, cab_h))
    wb = L * u(0.28, 0.33)
    for x in (wb, -wb):
        axle_wheels(p, x, W / 2 - 0.1, r, 0.22)
    extra = budget - len(p)
    if extra >= 2:  # windscreen and rear window, raked
        rake = u(0.35, 0.7)
        for sgn in (1, -1):
            p.box((cab_x + sgn * cab_l / 2, 0, z0 + body_h / 2 + cab_h / 2), (0.04, W * 0.85, cab_h / math.cos(rake) * 0.95), (0, -sgn * rake, 0))
    if extra >= 6:
        with p.mirror(1):
            p.box((L / 2 + 0.01, W / 2 - 0.2, z0 + 0.1), (0.03, 0.25, 0.1))  # headlight
            p.box((-L / 2 - 0.01, W / 2 - 0.2, z0 + 0.1), (0.03, 0.25, 0.1))  # tail light
    if extra >= 10:
        for sgn in (1, -1):
            p.box((sgn * (L / 2 + 0.04), 0, clear + 0.15), (0.1, W * 0.95, 0.12))  # bumpers
    if extra >= 14:
        side_windows(p, cab_x - cab_l / 2 + 0.1, cab_x + cab_l / 2 - 0.1, z0 + body_h / 2 + cab_h / 2, cab_h * 0.7, W * 0.45, 2)
        with p.mirror(1):
            p.box((cab_x + cab_l / 2 + 0.05, W / 2 + 0.08, z0 + body_h / 2 + 0.05), (0.1, 0.14, 0.08))  # mirrors
    if extra >= 22 and rng.random() < 0.5:
        p.box((-L / 2 + 0.1, 0, z0 + body_h / 2 + 0.12), (0.2, W * 0.9, 0.03))  # spoiler
        with p.mirror(1):
            p.box((-L / 2 + 0.1, W * 0.35, z0 + body_h / 2 + 0.05), (0.05, 0.04, 0.12))
    return p


@family("vehicle", (7, 26), weight=1.0)
def truck(rng, budget):
    u = rng.uniform
    p = Parts()
    W = u(2.2, 2.5)
    r = u(0.45, 0.55)
    cab_l, cab_h = u(1.8, 2.4), u(1.8, 2.4)
    load_l = u(3.0, 8.0)
    frame_z = r + 0.25
    p.box((0, 0, frame_z), (cab_l + load_l + 0.4, W * 0.6, 0.25))  # chassis
    x_cab = (load_l + 0.4) / 2
    p.box((x_cab, 0, frame_z + 0.1 + cab_h / 2), (cab_l, W, cab_h))
    box_h = u(0.6, 2.8)
    flatbed = rng.random() < 0.3
    x_load = x_cab - cab_l / 2 - 0.2 - load_l / 2
    if flatbed:
        p.box((x_load, 0, frame_z + 0.2), (load_l, W, 0.15))
    else:
        p.box((x_load, 0, frame_z + 0.15 + box_h / 2), (load_l, W, box_h))
    axles = [x_cab] + [x_load - load_l * 0.3 + k * 2.2 * r for k in range(1 + int(load_l > 5))]
    for x in axles:
        axle_wheels(p, x, W / 2 - 0.2, r, 0.35)
    extra = budget - len(p)
    if extra >= 2:
        p.box((x_cab + cab_l / 2 + 0.01, 0, frame_z + 0.1 + cab_h * 0.65), (0.03, W * 0.85, cab_h * 0.45))  # windscreen
        p.box((x_cab + cab_l / 2 + 0.12, 0, frame_z), (0.2, W, 0.35))  # bumper
    if extra >= 6:
        with p.mirror(1):
            p.cyl((x_cab - cab_l / 2 + 0.4, W / 2 - 0.1, frame_z - 0.1), 0.25, 0.9, (0, HALF_PI, 0))  # fuel tank
            p.box((x_cab + cab_l / 2 + 0.1, W / 2 + 0.15, frame_z + cab_h * 0.7), (0.05, 0.15, 0.3))  # mirror
    if extra >= 10:
        p.cyl((x_cab - cab_l / 2 - 0.1, W / 2 - 0.2, frame_z + cab_h * 0.9), 0.07, cab_h * 1.3)  # exhaust stack
        with p.mirror(1):
            p.box((x_cab + cab_l / 2 + 0.02, W / 2 - 0.25, frame_z + 0.3), (0.03, 0.3, 0.15))  # lights
    if flatbed and extra >= 14:
        n = fit(budget, len(p), 1, 1, 8)
        for i in range(n):  # crates on the bed
            s = u(0.6, 1.2)
            p.box((x_load - load_l / 2 + (i + 0.5) * load_l / n, u(-0.3, 0.3), frame_z + 0.275 + s / 2), (min(s, load_l / n * 0.9), s, s))
    return p


@family("vehicle", (6, 68), weight=1.0)
def bus(rng, budget):
    u = rng.uniform
    p = Parts()
    L, W, H = u(8.0, 13.0), u(2.4, 2.55), u(2.8, 3.3)
    r = u(0.45, 0.52)
    double = rng.random() < 0.2
    H = H + 1.3 if double else H
    z0 = r * 0.7
    p.box((0, 0, z0 + H / 2), (L, W, H))
    for x in (L / 2 - 2.5, -L / 2 + 3.0):
        axle_wheels(p, x, W / 2 - 0.25, r, 0.3)
    p.box((L / 2 + 0.01, 0, z0 + H * 0.62), (0.03, W * 0.9, H * 0.5))  # windscreen
    decks = 2 if double else 1
    n = fit(budget, len(p) + 2, 2 * decks, 0, 14)
    deck_h = H / decks
    for k in range(decks):
        side_windows(p, -L / 2 + 0.6, L / 2 - 1.4, z0 + deck_h * (k + 0.68), deck_h * 0.38, W / 2, n)
    if len(p) < budget:
        p.box((L / 2 - 0.8, -W / 2 - 0.01, z0 + H * 0.4 / decks), (0.9, 0.02, H * 0.75 / decks))  # door
    if len(p) < budget:
        p.box((L / 2 + 0.02, 0, z0 + H - 0.2), (0.04, W * 0.6, 0.25))  # destination sign
    if len(p) + 4 <= budget:
        with p.mirror(1):
            p.box((L / 2 + 0.03, W / 2 - 0.3, z0 + 0.35), (0.05, 0.25, 0.15))
            p.box((L / 2 + 0.15, W / 2 + 0.1, z0 + H * 0.75), (0.06, 0.15, 0.3))
    return p


def wagon(p: Parts, x, length, width, height, wheel_r, kind, windows=0, skirted=False):
    """One rail wagon (coach with ``windows`` per side, tank car or open hopper) on two bogies."""
    z = wheel_r * 2 + 0.2
    if kind == 0:
        p.box((x, 0, z + height / 2), (length, width, height))
        side_windows(p, x - length / 2 + 0.5, x + length / 2 - 0.5, z + height * 0.62, height * 0.3, width / 2, windows, gap=0.5)
    elif kind == 1:
        p.box((x, 0, z + 0.1), (length, width, 0.2))
        p.cyl((x, 0, z + 0.2 + width * 0.45), width * 0.45, length * 0.9, (0, HALF_PI, 0))
    else:
        p.box((x, 0, z + height * 0.3), (length, width, height * 0.6))
        p.box((x, 0, z + height * 0.6 + 0.2), (length * 0.9, width * 0.9, 0.4))  # load heap
    for sgn in (1, -1):
        bx = x + sgn * length * 0.35
        p.box((bx, 0, wheel_r + 0.05), (1.8, width * 0.7, 0.3))  # bogie frame
        if skirted:  # modern stock: a skirt hides the wheels entirely
            with p.mirror(1):
                p.box((bx, width * 0.35 + 0.12, wheel_r * 1.1), (2.6, 0.1, wheel_r * 2.0))
            continue
        with p.mirror(1):  # side frame hiding the inner wheel of each pair
            p.box((bx, width * 0.35 + 0.12, wheel_r), (2.2, 0.1, wheel_r * 1.2))
        axle_wheels(p, bx, width * 0.35 + 0.05, wheel_r, 0.12)


@family("vehicle", (10, 140), weight=0.6)
def train(rng, budget):
    u = rng.uniform
    p = Parts()
    W, wr = u(2.6, 3.1), u(0.4, 0.5)
    Ll = u(10, 16)
    steam = rng.random() < 0.4
    z = wr * 2 + 0.2
    if steam:
        p.box((0, 0, z + 0.15), (Ll, W * 0.8, 0.3))
        p.cyl((Ll * 0.1, 0, z + 0.3 + W * 0.35), W * 0.35, Ll * 0.7, (0, HALF_PI, 0))  # boiler
        p.cyl((Ll * 0.38, 0, z + 0.3 + W * 0.9), 0.25, W * 0.6)  # smokestack
        p.box((-Ll * 0.38, 0, z + 1.5), (Ll * 0.24, W, 2.6))  # cab
        for i in range(3):
            axle_wheels(p, -Ll * 0.2 + i * 2.2 * wr * 1.6, W * 0.35, wr * 1.6, 0.15)
    else:
        H = u(3.0, 3.6)
        p.box((0, 0, z + H / 2), (Ll, W, H))
        p.box((Ll / 2 + 0.01, 0, z + H * 0.7), (0.03, W * 0.8, H * 0.3))  # windscreen
        for sgn in (1, -1):
            bx = sgn * Ll * 0.33
            p.box((bx, 0, wr + 0.05), (2.4, W * 0.7, 0.3))
            for dx in (-0.7, 0.7):
                axle_wheels(p, bx + dx, W * 0.35 + 0.05, wr, 0.12)
    # Up to four wagons keep the train from becoming a line; more budget buys windows.
    n = fit(budget, len(p), 14, 0, 4)
    kinds = [int(rng.integers(3)) if rng.random() < 0.3 else 0 for _ in range(n)]
    coaches = max(1, kinds.count(0))
    windows = fit(budget, len(p) + 14 * n, 2 * coaches, 0, 12)
    skirted = not steam and rng.random() < 0.5
    x = -Ll / 2
    for kind in kinds:
        L = u(12.0, 16.0)
        x -= 0.8
        p.box((x + 0.4, 0, z), (0.8, 0.3, 0.3))  # coupler
        wagon(p, x - L / 2, L, W, u(2.5, 3.5), wr, kind, windows, skirted)
        x -= L
    return p


@family("vehicle", (8, 64), weight=1.2)
def plane(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(10.0, 60.0)
    R = L * u(0.045, 0.07)
    span = L * u(0.8, 1.2)
    z = R + L * 0.05
    body = L * 0.78
    p.cyl((0, 0, z), R, body, (0, HALF_PI, 0))
    p.ball((body / 2, 0, z), (L * 0.14, 2 * R, 2 * R))  # nose
    p.cyl((-body / 2 - L * 0.06, 0, z + R * 0.3), R * 0.6, L * 0.12, (0, HALF_PI + 0.15, 0))  # tail cone
    sweep = u(0.0, 0.6)
    chord = L * u(0.1, 0.16)
    with p.mirror(1):
        c = span / 4 + R / 2
        p.box((L * 0.05 - math.tan(sweep) * c * 0.5, c, z - R * 0.4), (chord, span / 2, chord * 0.12), (0, 0, -sweep))
        p.box((-body / 2 - L * 0.02, R + span * 0.08, z + R * 0.4), (chord * 0.5, span * 0.16, chord * 0.06), (0, 0, -sweep))
    p.box((-body / 2 - L * 0.04, 0, z + R + L * 0.06), (chord * 0.7, chord * 0.07, L * 0.12))  # fin
    engines = int(rng.integers(0, 3)) if budget > 8 else 0
    for k in range(engines):
        with p.mirror(1):
            y = span * (0.15 + 0.15 * k) + R / 2
            p.cyl((L * 0.1 - math.tan(sweep) * y, y, z - R * 0.9), R * 0.35, L * 0.09, (0, HALF_PI, 0))
    if len(p) + 3 <= budget:  # landing gear
        p.cyl((body * 0.4, 0, z * 0.35), R * 0.25, R * 0.3, (HALF_PI, 0, 0))
        with p.mirror(1):
            p.cyl((0, R * 0.7, z * 0.35), R * 0.3, R * 0.35, (HALF_PI, 0, 0))
    n = fit(budget, len(p) + 1, 2, 0, 24)
    if n:
        p.box((body / 2 - 0.2, 0, z + R * 0.45), (L * 0.04, R * 1.2, R * 0.3), (0, 0.5, 0))  # cockpit glazing
        side_windows(p, -body * 0.4, body * 0.4, z + R * 0.3, R * 0.2, R * 0.97, n, gap=body * 0.8 / n * 0.5)
    return p


@family("vehicle", (8, 16), weight=1.5)
def helicopter(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(8.0, 16.0)
    cab = L * u(0.28, 0.36)
    skid_h = L * 0.08
    cz = skid_h + cab * 0.35
    if rng.random() < 0.5:
        p.ball((L * 0.15, 0, cz), (cab, cab * 0.6, cab * 0.65))
    else:
        p.box((L * 0.15, 0, cz), (cab, cab * 0.55, cab * 0.6))
    boom = L * 0.55
    p.cyl((L * 0.15 - cab * 0.4 - boom / 2, 0, cz + cab * 0.1), cab * 0.08, boom, (0, HALF_PI, 0))
    tail_x = L * 0.15 - cab * 0.4 - boom
    p.box((tail_x, 0, cz + cab * 0.3), (cab * 0.2, 0.05 * cab, cab * 0.5), (0, -0.3, 0))  # fin
    mast = cz + cab * 0.33
    p.cyl((L * 0.15, 0, mast + 0.15), cab * 0.05, 0.3)
    blades = int(rng.integers(2, 6))
    for k in range(blades):
        a = math.pi * 2 * k / blades + u(0, 1) * (k == 0)
        R = L * 0.45
        p.box((L * 0.15 + R / 2 * math.cos(a), R / 2 * math.sin(a), mast + 0.3), (R, 0.35, 0.05), (0, 0, a))
    p.box((tail_x, cab * 0.04, cz + cab * 0.4), (cab * 0.5, 0.04, 0.2))  # tail rotor
    if budget > 12:
        with p.mirror(1):
            p.cyl((L * 0.15, cab * 0.35, 0.06), 0.06, cab * 1.4, (0, HALF_PI, 0))  # skids
            p.rod((L * 0.15 + cab * 0.3, cab * 0.35, 0.06), (L * 0.15 + cab * 0.25, cab * 0.2, cz - cab * 0.25), 0.06)
            p.rod((L * 0.15 - cab * 0.3, cab * 0.35, 0.06), (L * 0.15 - cab * 0.25, cab * 0.2, cz - cab * 0.25), 0.06)
    else:
        p.box((L * 0.15, 0, skid_h / 2), (cab * 0.8, cab * 0.6, skid_h))
    return p


@family("vehicle", (3, 48), weight=1.2)
def boat(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(4.0, 40.0)
    W, D = L * u(0.22, 0.33), L * u(0.08, 0.14)
    steps = fit(budget, 10, 1, 1, 4)
    for i in range(steps):  # hull: layers narrowing to the keel
        f = (i + 1) / steps
        p.box((-L * 0.04 * (1 - f), 0, D * (i + 0.5) / steps), (L * (0.75 + 0.2 * f), W * (0.55 + 0.45 * f), D / steps))
    bow = L * 0.2
    p.box((L * 0.47, 0, D * 0.6), (bow / math.sqrt(2), bow / math.sqrt(2), D * 0.8), (0, 0, math.pi / 4))
    sail = rng.random() < 0.35
    if sail:
        mh = L * u(0.9, 1.3)
        p.cyl((L * 0.1, 0, D + mh / 2), L * 0.012, mh)
        p.box((-L * 0.05, 0, D + mh * 0.55), (L * 0.28, L * 0.005, mh * 0.8))  # sail
        p.cyl((-L * 0.05, 0, D + mh * 0.14), L * 0.01, L * 0.32, (0, HALF_PI, 0))  # boom
    else:
        ch = D * u(0.8, 1.8)
        p.box((-L * 0.1, 0, D + ch / 2), (L * 0.35, W * 0.7, ch))
        if L > 15:
            p.box((-L * 0.05, 0, D + ch * 1.35), (L * 0.18, W * 0.6, ch * 0.7))
            p.cyl((-L * 0.25, 0, D + ch * 1.5), W * 0.12, ch * 1.4)  # funnel
    n = fit(budget, len(p), 2, 0, 20)
    if n:  # railing posts along both sides
        with p.mirror(1):
            for i in range(n):
                p.box((-L * 0.4 + L * 0.8 * (i + 0.5) / n, W / 2 - 0.05, D + 0.45), (0.05, 0.05, 0.9))
    return p


@family("vehicle", (6, 21), weight=1.0)
def rocket(rng, budget):
    u = rng.uniform
    p = Parts()
    R = u(1.5, 5.0)
    stages = int(rng.integers(1, 4))
    z = R * 0.5
    r = R
    for s in range(stages):
        h = R * u(3, 7) / (s + 1)
        p.cyl((0, 0, z + h / 2), r, h)
        z += h
        if s < stages - 1:
            p.cyl((0, 0, z + R * 0.15), r * 0.95, R * 0.3)  # interstage
            z += R * 0.3
            r *= u(0.7, 1.0)
    cone = fit(budget, len(p) + 4, 1, 1, 8)
    if cone == 1:
        p.ball((0, 0, z), (2 * r, 2 * r, 4 * r))
    else:
        ch = r * 2.5
        lathe_cone = [(0, 0, z + ch * (i + 0.5) / cone) for i in range(cone)]
        for i, c in enumerate(lathe_cone):
            p.cyl(c, r * (1 - (i + 0.5) / cone) ** 0.7 + 0.05, ch / cone)
    p.cyl((0, 0, R * 0.25), R * 0.6, R * 0.5)  # engine bell
    fins = 4 if rng.random() < 0.6 else 3
    for k in range(fins):
        a = 2 * math.pi * k / fins
        p.box((math.cos(a) * R * 1.4, math.sin(a) * R * 1.4, R * 1.5), (R * 0.9, R * 0.1, R * 2.0), (0, 0, a))
    if len(p) + 2 <= budget and rng.random() < 0.5:
        boosters = 2 if rng.random() < 0.6 else 4
        for k in range(boosters):
            a = 2 * math.pi * k / boosters + math.pi / 4
            bh = R * 4
            p.cyl((math.cos(a) * R * 1.45, math.sin(a) * R * 1.45, R * 0.5 + bh / 2), R * 0.45, bh)
            if len(p) < budget:
                p.ball((math.cos(a) * R * 1.45, math.sin(a) * R * 1.45, R * 0.5 + bh), (R * 0.9, R * 0.9, R * 1.4))
    return p


@family("vehicle", (17, 123), weight=0.6)
def bicycle(rng, budget):
    u = rng.uniform
    p = Parts()
    r = u(0.3, 0.36)
    wb = u(0.95, 1.1)
    rear, front = (-wb / 2, 0, r), (wb / 2, 0, r)
    # Spoked wheels need an open rim, or their spokes would be buried in a solid disc.
    spoked = budget >= 36
    rim = 8 if budget < 60 else 16
    for c in (rear, front):
        if spoked:
            ring_xz(p, c, r, 0.035, rim)
        else:
            p.cyl(c, r, 0.035, (HALF_PI, 0, 0))  # wheel as a disc
        p.cyl(c, 0.03, 0.1, (HALF_PI, 0, 0))  # hub
    crank = (-wb / 2 + 0.42, 0, 0.3)
    seat_top = (crank[0] - 0.16, 0, 0.3 + u(0.5, 0.6))
    head = (wb / 2 - 0.15, 0, 0.3 + u(0.45, 0.55))
    tube = 0.035
    p.rod(crank, seat_top, tube)  # seat tube
    p.rod(crank, (head[0], 0, head[2] - 0.15), tube)  # down tube
    p.rod((seat_top[0], 0, seat_top[2] - 0.05), head, tube)  # top tube
    p.rod(head, front, tube * 0.9)  # fork
    p.rod(head, (head[0] - 0.04, 0, head[2] + 0.18), tube)  # stem
    p.hrod((head[0] - 0.04, 0, head[2] + 0.18), u(0.45, 0.6), 0.025, yaw=HALF_PI)  # bars
    with p.mirror(1):
        p.rod((crank[0], 0.04, crank[2]), (rear[0], 0.04, rear[2]), 0.02)  # chain stays
        p.rod((seat_top[0], 0.03, seat_top[2] - 0.05), (rear[0], 0.04, rear[2]), 0.02)  # seat stays
    p.box((seat_top[0] - 0.02, 0, seat_top[2] + 0.08), (0.26, 0.14, 0.05))  # saddle
    p.rod(seat_top, (seat_top[0] - 0.02, 0, seat_top[2] + 0.06), 0.025)
    p.cyl(crank, 0.09, 0.02, (HALF_PI, 0, 0))  # chainring
    if len(p) + 4 <= budget:
        with p.mirror(1):
            p.box((crank[0], 0.1, crank[2]), (0.03, 0.02, 0.34), (0, 0.5, 0))  # crank arm
            p.box((crank[0] + 0.08, 0.14, crank[2] - 0.15), (0.1, 0.08, 0.02))  # pedal
    spokes = fit(budget, len(p), 2, 0, 36) if spoked else 0
    for c in (rear, front):
        for k in range(spokes):
            a = math.pi * k / max(spokes, 1)  # each diameter bar makes two spokes
            p.box(c, (2 * r * 0.94, 0.004, 0.004), (0, a, 0))
    return p
