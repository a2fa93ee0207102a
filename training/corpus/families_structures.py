"""Buildings and structures: houses, towers, skyscrapers, bridges, fences, gates, stairs.

These are the corpus's large assemblies: windows, pickets, steps and braces repeat, so
``budget`` can be spent one primitive at a time up to the 144 limit.
"""
from __future__ import annotations

import math

from primitive_anything_addon.core.primitives import CUBOID

from .builders import Parts, family, fit, resolvable

HALF_PI = math.pi / 2


def window_grid(p: Parts, face_y, x0, x1, z0, z1, cols, rows, size_frac=0.6, depth=0.06, facing=-1):
    """A grid of window boxes proud of the wall plane y = face_y (facing -y by default)."""
    if cols <= 0 or rows <= 0:
        return
    px, pz = (x1 - x0) / cols, (z1 - z0) / rows
    for r in range(rows):
        for c in range(cols):
            p.box((x0 + px * (c + 0.5), face_y + facing * depth / 2, z0 + pz * (r + 0.5)), (px * size_frac, depth, pz * size_frac))


def grid_shape(count, aspect):
    """(cols, rows) with cols * rows <= count and cols / rows near ``aspect``."""
    rows = max(1, int(round(math.sqrt(max(count, 1) / max(aspect, 1e-3)))))
    cols = max(1, count // rows)
    return cols, rows


@family("structure", (3, 66), weight=2.0)
def house(rng, budget):
    u = rng.uniform
    p = Parts()
    W, D = u(6.0, 14.0), u(5.0, 10.0)
    floors = int(rng.integers(1, 3))
    H = floors * u(2.6, 3.0)
    p.box((0, 0, H / 2), (W, D, H))
    pitch = u(0.35, 0.8)
    style = rng.integers(3)
    over = 0.3
    if style == 0:  # gable roof from two tilted slabs meeting at the ridge
        slope = (D / 2 + over) / math.cos(pitch)
        with p.mirror(1):  # the +y slab turns by -pitch about x so that it falls towards +y
            p.box((0, (D / 2 - over) / 2, H + math.tan(pitch) * (D / 4 + over / 2) - 0.1), (W + 2 * over, slope, 0.2), (-pitch, 0, 0))
        gable = D / 2 * math.tan(pitch)
        p.box((0, 0, H + gable * 0.3), (W, D * 0.6, gable * 0.6))  # attic block under the ridge
    elif style == 1:  # flat roof with a parapet
        p.box((0, 0, H + 0.15), (W + 0.2, D + 0.2, 0.3))
    else:  # hip roof as stacked shrinking slabs
        layers = 3
        for i in range(layers):
            f = 1 - i / layers
            p.box((0, 0, H + 0.25 * (i + 0.5) * 2), (W * f + over, D * f + over, 0.5))
    p.box((u(-W / 4, W / 4), -D / 2 - 0.05, 1.05), (1.0, 0.1, 2.1))  # door
    if len(p) + 1 < budget and rng.random() < 0.7:
        ch = u(2.0, 3.5)
        p.box((W * u(0.15, 0.35), D * u(-0.2, 0.2), H + ch / 2 - 0.5), (0.6, 0.6, ch))  # chimney, from the ceiling up
    left = budget - len(p)
    if left > 2:
        per_wall = max(1, left // (2 if left < 12 else 4))
        cols, rows = grid_shape(per_wall, W / H * 0.8)
        rows = min(rows, floors)
        cols = max(1, min(cols, int(W / 1.2)))
        window_grid(p, -D / 2, -W / 2 + 0.5, W / 2 - 0.5, 0.6, H - 0.2, cols, rows)
        window_grid(p, D / 2, -W / 2 + 0.5, W / 2 - 0.5, 0.6, H - 0.2, cols, rows, facing=1)
        if left >= 12:
            c2 = max(1, min(cols, int(D / 1.2)))
            start = len(p)
            window_grid(p, -W / 2, -D / 2 + 0.5, D / 2 - 0.5, 0.6, H - 0.2, c2, rows)
            p.moved(yaw=-HALF_PI, start=start)  # turn that row onto the +x wall ...
            p.mirror_from(start, 0)  # ... and mirror it onto the -x wall
    if len(p) + 4 <= budget and rng.random() < 0.5:  # porch roof on posts
        with p.mirror(0):
            p.box((1.0, -D / 2 - 1.3, 1.2), (0.15, 0.15, 2.4))
        p.box((0, -D / 2 - 0.75, 2.45), (2.6, 1.6, 0.12))
        p.box((0, -D / 2 - 0.8, 0.1), (2.6, 1.6, 0.2))
    return p


@family("structure", (4, 133), weight=1.5)
def tower(rng, budget):
    u = rng.uniform
    p = Parts()
    style = rng.integers(3)
    if style == 0:  # lattice tower: four legs and braced levels
        H, B = u(8.0, 40.0), u(2.0, 6.0)
        top = B * u(0.2, 0.5)
        with p.mirror(0), p.mirror(1):
            p.rod((B / 2, B / 2, 0), (top / 2, top / 2, H), B * 0.05, CUBOID)
        levels = fit(budget, 6, 8, 1, 16)
        for i in range(1, levels + 1):
            z = H * i / (levels + 1)
            w = B + (top - B) * z / H
            with p.mirror(1):
                p.box((0, w / 2, z), (w, B * 0.03, B * 0.03))
            with p.mirror(0):
                p.box((w / 2, 0, z), (B * 0.03, w, B * 0.03))
            if len(p) + 4 <= budget:
                zn = H * (i + 1) / (levels + 1)
                wn = B + (top - B) * zn / H
                with p.mirror(1):
                    p.rod((-w / 2, w / 2, z), (wn / 2, wn / 2, zn), B * 0.02, CUBOID)
                with p.mirror(0):
                    p.rod((w / 2, -w / 2, z), (wn / 2, wn / 2, zn), B * 0.02, CUBOID)
        p.box((0, 0, H + 0.5), (top * 1.5, top * 1.5, 1.0))
    elif style == 1:  # water tower: tank on legs
        H, R = u(8.0, 20.0), u(2.0, 4.0)
        legs = 4 if rng.random() < 0.6 else 6
        for k in range(legs):
            a = 2 * math.pi * k / legs
            p.rod((R * 1.1 * math.cos(a), R * 1.1 * math.sin(a), 0), (R * 0.8 * math.cos(a), R * 0.8 * math.sin(a), H), 0.3)
        p.cyl((0, 0, H + R * 0.6), R, R * 1.2)
        if rng.random() < 0.6:
            p.ball((0, 0, H + R * 1.2), (2 * R, 2 * R, R))  # domed roof
        else:
            p.cyl((0, 0, H + R * 1.3), R * 0.6, R * 0.2)  # hatch
        rings = fit(budget, len(p), legs, 0, 4)
        for i in range(rings):
            z = H * (i + 1) / (rings + 1)
            rr = R * (1.1 - 0.3 * z / H)
            for k in range(legs):
                a0, a1 = 2 * math.pi * k / legs, 2 * math.pi * (k + 1) / legs
                p.rod((rr * math.cos(a0), rr * math.sin(a0), z), (rr * math.cos(a1), rr * math.sin(a1), z), 0.15, CUBOID)
    else:  # lighthouse / keep: stacked drums
        R = u(2.0, 5.0)
        drums = fit(budget, 4, 1, 1, 8)
        z = 0.0
        r = R
        for i in range(drums):
            h = u(2.0, 6.0)
            p.column((0, 0, z + h / 2), r, h, rng.random() < 0.75)
            z += h
            r *= u(0.8, 0.97)
        p.cyl((0, 0, z + 0.15), r * 1.3, 0.3)  # gallery
        p.cyl((0, 0, z + 1.3), r * 0.6, 2.0)  # lantern
        p.ball((0, 0, z + 2.3), (r * 1.3, r * 1.3, r * 0.9))
        n = fit(budget, len(p), 1, 0, 16)
        for k in range(n):  # gallery posts
            a = 2 * math.pi * k / max(n, 1)
            p.box((r * 1.2 * math.cos(a), r * 1.2 * math.sin(a), z + 0.8), (0.1, 0.1, 1.0))
    return p


@family("structure", (1, 72), weight=1.5)
def skyscraper(rng, budget):
    u = rng.uniform
    p = Parts()
    W, D = u(15.0, 40.0), u(15.0, 40.0)
    H = u(40.0, 200.0)
    tiers = int(rng.integers(1, 4))
    z = 0.0
    for i in range(tiers):
        h = H * (0.6 if i == 0 and tiers > 1 else 1.0 / tiers)
        f = 1 - 0.2 * i
        p.box((0, 0, z + h / 2), (W * f, D * f, h))
        z += h
    if rng.random() < 0.6:
        p.cyl((0, 0, z + H * 0.05), 0.5, H * 0.1)  # mast
    left = budget - len(p)
    # Vertical window bands (mullions) on the two long faces of the first tier.
    h0 = H * (0.6 if tiers > 1 else 1.0)
    bands = max(0, min(left // 2, 30))
    if bands:
        floors_split = rng.random() < 0.5 and bands >= 8
        cols, rows = (grid_shape(bands, W / h0 * 4) if floors_split else (bands, 1))
        window_grid(p, -D / 2, -W / 2 + 1, W / 2 - 1, 2.0, h0 - 2.0, cols, rows, size_frac=0.7, depth=0.4)
        window_grid(p, D / 2, -W / 2 + 1, W / 2 - 1, 2.0, h0 - 2.0, cols, rows, size_frac=0.7, depth=0.4, facing=1)
    left = budget - len(p)
    for k in range(min(left, 8)):  # rooftop plant
        s = u(2.0, 5.0)
        p.box((u(-W * 0.3, W * 0.3) * (1 - 0.2 * (tiers - 1)), u(-D * 0.3, D * 0.3) * (1 - 0.2 * (tiers - 1)), z + s / 2), (s, s, s * 0.6))
    return p


@family("structure", (5, 131), weight=1.5)
def bridge(rng, budget):
    u = rng.uniform
    p = Parts()
    L, W = u(20.0, 80.0), u(4.0, 12.0)
    H = u(4.0, 15.0)
    p.box((0, 0, H), (L, W, 0.8))  # deck
    piers = int(rng.integers(1, 4)) + 1
    round_piers = rng.random() < 0.5
    for i in range(piers):
        x = -L / 2 + L * i / (piers - 1) if piers > 1 else 0
        if round_piers:
            with p.mirror(1):
                p.cyl((x * 0.95, W * 0.3, (H - 0.4) / 2), W * 0.12, H - 0.4)
        else:
            p.box((x * 0.95, 0, (H - 0.4) / 2), (1.5, W * 0.8, H - 0.4))
    style = rng.integers(3)
    left = budget - len(p)
    if style == 0 and left >= 8:  # truss: posts and diagonals along both sides
        n = fit(budget, len(p) + 2, 4, 2, 30)
        th = u(3.0, 6.0)
        with p.mirror(1):
            p.box((0, W / 2, H + 0.4 + th), (L, 0.3, 0.3))  # top chord
            for i in range(n):
                x0 = -L / 2 + L * i / n
                x1 = x0 + L / n
                if i:  # vertical post; the pier carries the first panel's end
                    p.box((x0, W / 2, H + 0.4 + th / 2), (0.3, 0.3, th))
                p.rod((x0, W / 2, H + 0.4), (x1, W / 2, H + 0.4 + th), 0.25, CUBOID)
    elif style == 1 and left >= 6:  # arch under the deck from short straight pieces
        n = fit(budget, len(p), 2, 3, 30)
        span = L * 0.9
        pts = [(-span / 2 + span * k / n, 0, H * 0.2 + (H * 0.75) * math.sin(math.pi * k / n)) for k in range(n + 1)]
        with p.mirror(1):
            for a, b in zip(pts[:-1], pts[1:]):
                p.rod((a[0], W * 0.35, a[2]), (b[0], W * 0.35, b[2]), 0.6, CUBOID)
    else:  # railing posts and a top rail
        n = fit(budget, len(p) + 2, 2, 0, 60)
        with p.mirror(1):
            p.box((0, W / 2 - 0.1, H + 1.4), (L, 0.12, 0.12))
            for i in range(n):
                p.box((-L / 2 + L * (i + 0.5) / n, W / 2 - 0.1, H + 0.9), (0.12, 0.12, 1.0))
    return p


def fence_run(p: Parts, rng, L, h, posts, rails, pickets, pw, round_posts):
    """A straight fence along x, centred at the origin: posts, rails and pickets in front."""
    spacing = L / max(posts - 1, 1)
    for i in range(posts):
        p.column((-L / 2 + spacing * i, 0, h / 2 + 0.05), pw / 2, h + 0.1, round_posts)
    for j in range(rails):
        p.box((0, pw * 0.8, h * (0.2 + 0.7 * (j + 0.5) / rails)), (L, 0.03, 0.1))
    pitch = L / max(pickets, 1)
    for i in range(pickets):
        p.box((-L / 2 + pitch * (i + 0.5), pw * 0.8 + 0.03, h * 0.55), (pitch * 0.6, 0.02, h * 0.95))


@family("structure", (3, 144), weight=1.5)
def fence(rng, budget):
    """A straight fence or a closed rectangular pen of four runs.

    Pickets are capped so that neighbours stay two translation bins apart in the frame
    (the tokenizer could not tell denser ones apart).
    """
    u = rng.uniform
    p = Parts()
    h, pw = u(0.8, 1.8), u(0.08, 0.15)
    rails = int(rng.integers(1, 4))
    round_posts = rng.random() < 0.3
    pen = budget > 40 and rng.random() < 0.5
    sides = ((u(4.0, 12.0), 0.0), (u(4.0, 12.0), math.pi / 2)) if pen else ((u(1.5, 17.0), 0.0),)
    extent = max(L for L, _ in sides)
    per_side = budget / (4 if pen else 1)
    for k, (L, yaw) in enumerate(sides * (2 if pen else 1)):
        posts = max(2, min(8, int(L / 2.0) + 1))
        room = max(0, int(per_side) - posts - rails)
        pickets = min(room, resolvable(L, extent))
        start = len(p)
        fence_run(p, rng, L, h, posts, rails, pickets, pw, round_posts)
        if pen:  # runs 0 and 2 on y = +-W/2, runs 1 and 3 on x = +-L/2
            other = sides[1 - k % 2][0]
            sign = 1 if k < 2 else -1
            offset = (sign * other / 2, 0, 0) if k % 2 else (0, sign * other / 2, 0)
            p.moved(offset, yaw=yaw + (math.pi if k >= 2 else 0.0), start=start)
    return p


@family("structure", (7, 55), weight=1.0)
def gate(rng, budget):
    u = rng.uniform
    p = Parts()
    W, H = u(1.0, 4.0), u(1.0, 2.5)
    post = u(0.15, 0.4)
    with p.mirror(0):
        p.box((W / 2 + post / 2, 0, (H + 0.2) / 2), (post, post, H + 0.2))
        if rng.random() < 0.5:
            p.ball((W / 2 + post / 2, 0, H + 0.2 + post * 0.4), post * 0.9)
    leaves = 2 if W > 2 else 1
    lw = W / leaves
    bar = fit(budget, len(p) + 4 * leaves, leaves, 0, 20)
    round_bars = rng.random() < 0.4
    for k in range(leaves):
        x0 = -W / 2 + lw * k
        cx = x0 + lw / 2
        p.box((cx, 0, 0.15), (lw - 0.04, 0.05, 0.08))
        p.box((cx, 0, H - 0.05), (lw - 0.04, 0.05, 0.08))
        with p.mirror(0, cx):
            p.box((x0 + 0.05, 0, H / 2 + 0.05), (0.06, 0.05, H - 0.2))
        p.rod((x0 + 0.08, 0, 0.2), (x0 + lw - 0.08, 0, H - 0.1), 0.05, CUBOID)  # brace
        for i in range(bar):
            c = (x0 + lw * (i + 0.5) / bar, 0.03, H / 2 + 0.05)
            p.cyl(c, 0.015, H - 0.2) if round_bars else p.box(c, (0.025, 0.025, H - 0.2))
    if rng.random() < 0.3:
        p.box((0, 0, H + 0.45), (W + 2 * post, post * 0.8, 0.3))  # lintel
    return p


@family("structure", (2, 94), weight=1.5)
def stairs(rng, budget):
    u = rng.uniform
    p = Parts()
    rise, run = u(0.15, 0.2), u(0.25, 0.32)
    W = u(0.8, 2.0)
    rails = rng.random() < 0.6 and budget > 10
    per_step = 1 + (2 if rails and budget > 40 else 0)
    steps = fit(budget, 2 + 2 * rails, per_step, 2, 30)
    solid = rng.random() < 0.4
    for i in range(steps):
        if solid:
            p.box((0, run * (i + 0.5), rise * (i + 1) / 2), (W, run, rise * (i + 1)))
        else:
            p.box((0, run * (i + 0.5), rise * (i + 0.5) + rise * 0.5), (W, run + 0.02, 0.04))
        if per_step == 3:
            with p.mirror(0):
                p.box((W / 2 - 0.05, run * (i + 0.5), rise * (i + 1) + 0.45), (0.03, 0.03, 0.9))
    top = (0, run * steps, rise * steps)
    if not solid:
        with p.mirror(0):
            p.rod((W / 2 + 0.03, 0, 0), (W / 2 + 0.03, top[1], top[2]), 0.05, CUBOID, depth=0.25)  # stringers
    if rails:
        with p.mirror(0):
            p.rod((W / 2 - 0.05, run * 0.5, rise + 0.9), (W / 2 - 0.05, top[1] - run * 0.5, top[2] + 0.9), 0.05)
    return p
