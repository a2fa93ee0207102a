"""Furniture: chairs, stools, tables, desks, beds, sofas, shelves, cabinets, wardrobes.

Dimensions are real ones in metres (seat height ~0.45, table height ~0.74, a bed 2 m
long ...), jittered per sample.  ``budget`` is the primitive count the sampler would
like; builders spend it on their repeated elements (slats, books, drawers) and ignore it
where an object has a natural size.
"""
from __future__ import annotations

import math

import numpy as np

from primitive_anything_addon.core.primitives import CUBOID, CYLINDER

from .builders import Parts, family, fit, handle_bar, legs4

CHAIR_STYLES = ("plain", "slat", "ladder", "spindle", "arm", "office", "stacking")


def build_chair(p: Parts, rng, budget=12, style=None):
    """One chair facing -y, seat centred over the origin."""
    u = rng.uniform
    style = style or CHAIR_STYLES[rng.integers(len(CHAIR_STYLES))]
    w, d, h = u(0.40, 0.52), u(0.38, 0.50), u(0.42, 0.48)
    t = u(0.025, 0.07)
    back_h = u(0.35, 0.55)
    leg = u(0.025, 0.05)
    round_legs = rng.random() < 0.35
    if style == "office":
        p.box((0, 0, h - t / 2), (w, d, t))  # cushion
        p.cyl((0, 0, (h - t) / 2 + 0.05), 0.025, h - t - 0.1)  # gas column
        p.cyl((0, 0, 0.07), 0.045, 0.06)
        arms = int(rng.integers(4, 6))
        for i in range(arms):
            a = 2 * math.pi * i / arms
            x, y = 0.3 * math.cos(a), 0.3 * math.sin(a)
            p.rod((0, 0, 0.07), (x, y, 0.05), 0.035, CUBOID)
            if budget > 10:
                p.ball((x, y, 0.025), (0.05, 0.05, 0.05))
        p.box((0, d / 2 - 0.02, h + 0.1 + back_h / 2), (w * 0.95, 0.06, back_h))
        p.box((0, d / 2 - 0.01, h + 0.05), (0.06, 0.03, 0.14))
        if rng.random() < 0.6:
            with p.mirror(0):
                p.box((w / 2 + 0.03, 0, h + 0.22), (0.05, d * 0.6, 0.03))
                p.box((w / 2 + 0.03, 0, h + 0.1), (0.03, 0.03, 0.22))
        return
    p.box((0, 0, h - t / 2), (w, d, t))
    hx, hy = w / 2 - leg / 2, d / 2 - leg / 2
    front_legs_h = h - t
    with p.mirror(0):  # front legs
        p.column((hx, -hy, front_legs_h / 2), leg / 2, front_legs_h, round_legs)
    posts_in_back = style in ("slat", "ladder", "spindle", "arm") or rng.random() < 0.5
    top = h + back_h
    with p.mirror(0):  # back legs, possibly running up as the back posts
        if posts_in_back:
            p.box((hx, hy, top / 2), (leg, leg, top))
        else:
            p.column((hx, hy, front_legs_h / 2), leg / 2, front_legs_h, round_legs)
    rail = u(0.04, 0.1)
    inner = w - 2 * leg if posts_in_back else w
    if style in ("plain", "stacking") or not posts_in_back:
        p.box((0, hy, h + back_h / 2), (inner, u(0.02, 0.05), back_h))  # panel resting on the seat
    else:
        p.box((0, hy, top - rail / 2), (inner, leg * 0.8, rail))  # top rail
        span = back_h - rail
        if style in ("slat", "spindle", "arm"):
            n = fit(budget, 12, 1, 2, 9)
            gap = inner / (n + 1)
            for i in range(n):
                x = -inner / 2 + gap * (i + 1)
                if style == "spindle":
                    p.cyl((x, hy, h + span / 2), 0.012, span)
                else:
                    p.box((x, hy, h + span / 2), (min(gap * 0.5, 0.06), 0.018, span))
        else:  # ladder
            n = fit(budget, 10, 1, 2, 5)
            for i in range(n):
                z = h + span * (i + 0.6) / (n + 0.4)
                p.box((0, hy, z), (inner, leg * 0.6, rail * 0.6))
    if style == "arm":
        with p.mirror(0):
            p.box((w / 2 + 0.03, 0, h + 0.22), (0.05, d, 0.03))
            p.box((w / 2 + 0.03, -d / 2 + 0.03, h + 0.105), (0.035, 0.035, 0.2))
    if budget > 14 and rng.random() < 0.6:  # stretchers between the legs
        z = u(0.1, 0.2)
        with p.mirror(0):
            p.box((hx, 0, z), (leg * 0.6, 2 * hy, leg * 0.6))
        if rng.random() < 0.5:
            p.box((0, 0, z), (2 * hx, leg * 0.6, leg * 0.6))


@family("furniture", (6, 19), weight=3.0)
def chair(rng, budget):
    p = Parts()
    build_chair(p, rng, budget)
    return p


@family("furniture", (4, 9), weight=1.2)
def stool(rng, budget):
    u = rng.uniform
    p = Parts()
    h = u(0.42, 0.48) if rng.random() < 0.5 else u(0.62, 0.8)
    r = u(0.14, 0.2)
    t = u(0.03, 0.06)
    square = rng.random() < 0.35
    if square:
        p.box((0, 0, h - t / 2), (2 * r, 2 * r, t))
    else:
        p.cyl((0, 0, h - t / 2), r, t)
    n = 3 if rng.random() < 0.4 else 4
    splay = u(0.0, 0.08)
    leg = u(0.022, 0.04)
    ring_z = h * u(0.25, 0.4)
    for i in range(n):
        a = 2 * math.pi * (i + 0.5) / n
        c, s = math.cos(a), math.sin(a)
        top = (0.75 * r * c, 0.75 * r * s, h - t)
        foot = ((0.75 * r + splay) * c, (0.75 * r + splay) * s, 0.0)
        p.rod(foot, top, leg, CUBOID if square else CYLINDER)
    if budget > 6:  # foot ring
        f = ring_z / (h - t)
        pts = []
        for i in range(n):
            a = 2 * math.pi * (i + 0.5) / n
            rad = 0.75 * r + splay * (1 - f)
            pts.append((rad * math.cos(a), rad * math.sin(a), ring_z))
        for i in range(n):
            p.rod(pts[i], pts[(i + 1) % n], leg * 0.7, CYLINDER)
    return p


def build_table(p: Parts, rng, budget=8, round_top=None, coffee=None):
    """A table (dining, or coffee when ``coffee``); returns its half width, half depth, height."""
    u = rng.uniform
    coffee = rng.random() < 0.2 if coffee is None else coffee
    h = u(0.38, 0.46) if coffee else u(0.71, 0.77)
    t = u(0.02, 0.05)
    round_top = rng.random() < 0.35 if round_top is None else round_top
    leg = u(0.04, 0.08)
    if round_top:
        r = u(0.3, 0.6)
        p.cyl((0, 0, h - t / 2), r, t)
        if rng.random() < 0.5:  # pedestal
            p.cyl((0, 0, (h - t) / 2), u(0.04, 0.08), h - t)
            if rng.random() < 0.5:
                p.cyl((0, 0, 0.015), r * u(0.4, 0.6), 0.03)
            else:
                n = int(rng.integers(3, 5))
                for i in range(n):
                    a = 2 * math.pi * i / n
                    p.rod((0, 0, 0.04), (0.7 * r * math.cos(a), 0.7 * r * math.sin(a), 0.02), 0.05, CUBOID)
        else:
            k = r * 0.62
            legs4(p, k, k, h - t, leg, CYLINDER if rng.random() < 0.6 else CUBOID)
        return r, r, h
    w, d = u(0.8, 2.0), u(0.6, 1.0)
    if coffee:
        w, d = u(0.8, 1.3), u(0.45, 0.7)
    p.box((0, 0, h - t / 2), (w, d, t))
    inset = u(0.02, 0.08)
    hx, hy = w / 2 - inset - leg / 2, d / 2 - inset - leg / 2
    legs4(p, hx, hy, h - t, leg, CYLINDER if rng.random() < 0.3 else CUBOID)
    if budget > 6 and rng.random() < 0.7:  # apron
        a = u(0.06, 0.12)
        with p.mirror(1):
            p.box((0, hy, h - t - a / 2), (2 * hx, 0.02, a))
        with p.mirror(0):
            p.box((hx, 0, h - t - a / 2), (0.02, 2 * hy, a))
    if coffee and budget > 8 and rng.random() < 0.6:
        p.box((0, 0, 0.12), (2 * hx, 2 * hy, 0.02))
    return w / 2, d / 2, h


@family("furniture", (3, 10), weight=2.5)
def table(rng, budget):
    p = Parts()
    build_table(p, rng, budget)
    return p


@family("furniture", (5, 23), weight=1.2)
def desk(rng, budget):
    u = rng.uniform
    p = Parts()
    w, d, h, t = u(1.1, 1.8), u(0.55, 0.8), u(0.72, 0.76), u(0.025, 0.04)
    p.box((0, 0, h - t / 2), (w, d, t))
    ped_w = u(0.35, 0.45)
    sides = int(rng.integers(0, 3))  # 0, 1 or 2 drawer pedestals
    n_draw = fit(budget, 5 + 2 * sides, 2 * max(sides, 1), 1, 5)
    for x in (w / 2 - ped_w / 2, -w / 2 + ped_w / 2)[:sides]:
        p.box((x, 0, (h - t) / 2), (ped_w, d * 0.95, h - t))
        dh = (h - t - 0.06) / n_draw
        for i in range(n_draw):
            z = 0.05 + dh * (i + 0.5)
            p.box((x, -d * 0.475 - 0.01, z), (ped_w - 0.03, 0.02, dh - 0.02))
            handle_bar(p, (x, -d * 0.475 - 0.02, z + dh * 0.25), ped_w * 0.4, 0.015)
    leg = u(0.04, 0.06)
    for x in (-w / 2 + leg, w / 2 - leg)[: 2 - sides]:  # ends without a pedestal stand on legs
        with p.mirror(1):
            p.box((x, d / 2 - leg, (h - t) / 2), (leg, leg, h - t))
    if sides < 2 and rng.random() < 0.5:
        p.box((0, d / 2 - 0.05, h * 0.6), (w * 0.7, 0.02, h * 0.4))  # modesty panel
    return p


@family("furniture", (5, 13), weight=1.2)
def bed(rng, budget):
    u = rng.uniform
    p = Parts()
    w = [0.9, 1.2, 1.4, 1.6, 1.8][rng.integers(5)] + u(0, 0.1)
    L = u(1.95, 2.15)
    base_h, mat = u(0.15, 0.4), u(0.15, 0.28)
    leg_h = u(0.05, 0.2) if rng.random() < 0.6 else 0.0
    p.box((0, 0, leg_h + base_h / 2), (w, L, base_h))
    p.box((0, -0.02, leg_h + base_h + mat / 2), (w - 0.05, L - 0.08, mat))
    if leg_h:
        legs4(p, w / 2 - 0.05, L / 2 - 0.05, leg_h, 0.07, CYLINDER if rng.random() < 0.5 else CUBOID)
    hb = u(0.4, 0.8)
    top = leg_h + base_h + mat + hb * 0.6
    p.box((0, L / 2 + 0.03, top / 2), (w + 0.04, 0.06, top))
    if rng.random() < 0.5:
        fb = leg_h + base_h + u(0.05, 0.3)
        p.box((0, -L / 2 - 0.03, fb / 2), (w + 0.04, 0.06, fb))
    if rng.random() < 0.25:  # four-poster
        with p.mirror(0), p.mirror(1):
            p.box((w / 2 + 0.03, L / 2 + 0.03, 1.0), (0.07, 0.07, 2.0))
        if budget > 12:
            with p.mirror(0):
                p.box((w / 2 + 0.03, 0, 1.97), (0.05, L + 0.06, 0.06))
    n_pillow = 1 if w < 1.2 else 2
    z = leg_h + base_h + mat
    for i in range(n_pillow):
        x = 0 if n_pillow == 1 else (i - 0.5) * w / 2
        if rng.random() < 0.3:
            p.ball((x, L / 2 - 0.25, z + 0.05), (w / n_pillow * 0.8, 0.35, 0.12))
        else:
            p.box((x, L / 2 - 0.25, z + 0.05), (w / n_pillow * 0.85, 0.35, 0.1))
    if rng.random() < 0.4:  # folded blanket
        p.box((0, -L * 0.3, z + 0.02), (w * 0.98, L * 0.25, 0.04))
    return p


@family("furniture", (9, 18), weight=1.5)
def sofa(rng, budget):
    u = rng.uniform
    p = Parts()
    seats = int(rng.integers(1, 5))
    seat_w = u(0.5, 0.65)
    arm = u(0.08, 0.25)
    w = seats * seat_w + 2 * arm
    d = u(0.8, 1.0)
    foot = u(0.0, 0.15)
    base = u(0.2, 0.3)
    p.box((0, 0, foot + base / 2), (w, d, base))
    cush = u(0.1, 0.18)
    back_t = u(0.15, 0.25)
    back_h = u(0.35, 0.55)
    split = budget > 8 and seats > 1
    if split:
        for i in range(seats):
            x = -w / 2 + arm + seat_w * (i + 0.5)
            p.box((x, -back_t / 2, foot + base + cush / 2), (seat_w - 0.01, d - back_t, cush))
            p.box((x, d / 2 - back_t - 0.06, foot + base + cush + back_h * 0.45), (seat_w - 0.01, 0.12, back_h * 0.8))
    else:
        p.box((0, -back_t / 2, foot + base + cush / 2), (w - 2 * arm, d - back_t, cush))
    p.box((0, d / 2 - back_t / 2, foot + base + back_h / 2 + cush / 2), (w, back_t, back_h + cush))
    arm_h = base + cush + u(0.1, 0.25)
    rolled = rng.random() < 0.3
    with p.mirror(0):
        p.box((w / 2 - arm / 2, 0, foot + arm_h / 2), (arm, d, arm_h))
        if rolled:
            p.cyl((w / 2 - arm / 2, 0, foot + arm_h), arm * 0.6, d, (1.5707963, 0, 0))
    if foot:
        round_feet = rng.random() < 0.5
        with p.mirror(0), p.mirror(1):
            p.column((w / 2 - 0.06, d / 2 - 0.06, foot / 2), 0.025, foot, round_feet)
    if budget > 12 and rng.random() < 0.5:  # throw cushions
        with p.mirror(0):
            p.box((w / 2 - arm - 0.2, d / 2 - back_t - 0.1, foot + base + cush + 0.2), (0.4, 0.12, 0.35), (0.25, 0, 0.2))
    return p


def books(p: Parts, rng, x0, x1, z, depth, max_h, count):
    """Books standing (sometimes leaning) on a shelf from x0 to x1 at height z."""
    x = x0
    for _ in range(count):
        t = rng.uniform(0.015, 0.05)
        if x + t > x1:
            break
        hgt = max_h * rng.uniform(0.55, 0.95)
        dep = depth * rng.uniform(0.6, 0.95)
        if rng.random() < 0.08 and x + 0.3 * hgt + t < x1:  # a leaning book
            p.box((x + 0.35 * hgt * 0.5 + t, 0, z + hgt * 0.47), (t, dep, hgt), (0, 0.35, 0))
            x += 0.35 * hgt + t + 0.005
        else:
            p.box((x + t / 2, 0, z + hgt / 2), (t, dep, hgt))
            x += t + rng.uniform(0.0, 0.01)
    return x


@family("furniture", (7, 144), weight=2.0)
def bookshelf(rng, budget):
    u = rng.uniform
    p = Parts()
    w, h, d = u(0.6, 1.4), u(0.8, 2.2), u(0.25, 0.4)
    t = u(0.015, 0.03)
    n = int(max(2, min(7, round(h / u(0.3, 0.4)))))
    with p.mirror(0):
        p.box((w / 2 - t / 2, 0, h / 2), (t, d, h))
    plinth = u(0.0, 0.08)
    gap = (h - plinth - t) / n
    for i in range(n + 1):
        p.box((0, 0, plinth + t / 2 + gap * i), (w - 2 * t, d, t))
    if plinth:
        p.box((0, -d / 2 + 0.02, plinth / 2), (w - 2 * t, 0.02, plinth))
    if rng.random() < 0.5:
        p.box((0, d / 2 - 0.005, h / 2), (w - 2 * t, 0.01, h - 0.01))
    left = budget - len(p)
    if left > 0:
        per = left / n
        for i in range(n):
            if rng.random() < 0.15:
                continue
            k = int(per * rng.uniform(0.7, 1.3))
            if k <= 0:
                continue
            z = plinth + t + gap * i
            start = -w / 2 + t + rng.uniform(0, 0.3) * (w - 2 * t) * (k < 8)
            books(p, rng, start, w / 2 - t, z, d - 0.02, gap - t - 0.02, k)
    return p


@family("furniture", (7, 65), weight=1.5)
def cabinet(rng, budget):
    u = rng.uniform
    p = Parts()
    w, h, d = u(0.4, 1.6), u(0.5, 1.3), u(0.35, 0.6)
    feet = u(0.0, 0.15)
    p.box((0, 0, feet + h / 2), (w, d, h))
    if feet:
        fk = CYLINDER if rng.random() < 0.5 else CUBOID
        with p.mirror(0), p.mirror(1):
            if fk == CYLINDER:
                p.cyl((w / 2 - 0.05, d / 2 - 0.05, feet / 2), 0.025, feet)
            else:
                p.box((w / 2 - 0.05, d / 2 - 0.05, feet / 2), (0.05, 0.05, feet))
    if rng.random() < 0.5:
        p.box((0, 0, feet + h + 0.015), (w + 0.03, d + 0.03, 0.03))
    cols = 1 if w < 0.7 else int(rng.integers(1, 4))
    knob = rng.random() < 0.3
    per_drawer = 2 + (knob and cols == 1 and w > 0.6)
    rows = fit(budget, len(p), cols * per_drawer, 1, 10)
    dh = (h - 0.04) / rows
    dw = (w - 0.04) / cols
    for r in range(rows):
        z = feet + 0.02 + dh * (r + 0.5)
        for c in range(cols):
            x = -w / 2 + 0.02 + dw * (c + 0.5)
            p.box((x, -d / 2 - 0.01, z), (dw - 0.015, 0.02, dh - 0.015))
            if knob:
                if per_drawer == 3:
                    with p.mirror(0, x):
                        p.cyl((x + dw * 0.25, -d / 2 - 0.03, z), 0.012, 0.025, (1.5707963, 0, 0))
                else:
                    p.cyl((x, -d / 2 - 0.03, z), 0.012, 0.025, (1.5707963, 0, 0))
            else:
                handle_bar(p, (x, -d / 2 - 0.02, z), min(0.2, dw * 0.45), 0.015)
    return p


@family("furniture", (6, 35), weight=1.0)
def wardrobe(rng, budget):
    u = rng.uniform
    p = Parts()
    w, h, d = u(0.8, 2.2), u(1.8, 2.3), u(0.5, 0.65)
    plinth = u(0.05, 0.12)
    p.box((0, 0, plinth + (h - plinth) / 2), (w, d, h - plinth))
    p.box((0, 0.01, plinth / 2), (w - 0.04, d - 0.04, plinth))
    if rng.random() < 0.6:
        p.box((0, -0.01, h + 0.03), (w + 0.06, d + 0.04, 0.06))
    doors = max(2, min(4, int(round(w / u(0.45, 0.6)))))
    drawers = fit(budget, len(p) + 2 * doors, 2 * doors, 0, 3) if rng.random() < 0.5 else 0
    dz0 = plinth + 0.01
    drawer_h = 0.22
    for r in range(drawers):
        z = dz0 + drawer_h * (r + 0.5)
        for c in range(doors):
            x = -w / 2 + w / doors * (c + 0.5)
            p.box((x, -d / 2 - 0.01, z), (w / doors - 0.015, 0.02, drawer_h - 0.015))
            handle_bar(p, (x, -d / 2 - 0.02, z), 0.12, 0.015)
    z0 = dz0 + drawers * drawer_h
    door_h = h - 0.01 - z0
    for c in range(doors):
        x = -w / 2 + w / doors * (c + 0.5)
        p.box((x, -d / 2 - 0.01, z0 + door_h / 2), (w / doors - 0.01, 0.02, door_h - 0.01))
        side = 1 if c % 2 == 0 else -1
        handle_bar(p, (x + side * (w / doors / 2 - 0.05), -d / 2 - 0.02, z0 + door_h * 0.5), 0.25, 0.018, axis=2)
    return p


@family("furniture", (9, 101), weight=1.2)
def dining_set(rng, budget):
    """A table with identical chairs pulled up to it, each facing the table."""
    p = Parts()
    round_top = rng.random() < 0.3
    hx, hy, _ = build_table(p, rng, 10, round_top=round_top, coffee=False)
    style = CHAIR_STYLES[rng.integers(len(CHAIR_STYLES) - 2)]  # one style around the table
    chair_seed = int(rng.integers(1 << 30))
    per_chair = len(build_chair_parts(chair_seed, style))
    if round_top:
        room = max(2, int(2 * math.pi * (hx + 0.3) / 0.6))
    else:
        room = 2 * max(1, int(2 * hx / 0.55))
    n = fit(budget, len(p), per_chair, 1, room)
    for i in range(n):
        start = len(p)
        p.extend(build_chair_parts(chair_seed, style))
        if round_top:
            a = 2 * math.pi * i / n
            r = hx + rng.uniform(0.05, 0.15)
            # The chair faces -y; turning it by a - 90 degrees points its front at the centre.
            p.moved((r * math.cos(a), r * math.sin(a), 0), yaw=a - math.pi / 2, start=start)
        else:
            far_side, j = i % 2, i // 2
            per_side = (n + 1 - far_side) // 2  # the near side takes the odd chair
            x = -hx + 2 * hx * (j + 0.5) / per_side
            y = hy + rng.uniform(0.1, 0.2)
            p.moved((x, y if far_side else -y, 0), yaw=0.0 if far_side else math.pi, start=start)
    return p


def build_chair_parts(seed, style):
    """The same chair for the same seed: dining chairs come as a set."""
    p = Parts()
    build_chair(p, np.random.default_rng(seed), 10, style)
    return p
