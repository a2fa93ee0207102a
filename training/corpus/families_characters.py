"""Characters and animals from ellipsoids, cylinders and (blocky style) cuboids.

Characters face -y and are mirror-symmetric about x = 0 except for their pose: limbs
get small random swings so that the model sees symmetric bodies in asymmetric poses too.
"""
from __future__ import annotations

import math

from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, ELLIPSOID

from .builders import Parts, family

HALF_PI = math.pi / 2


def limb(p: Parts, joints, widths, kind):
    """A chain of rods through ``joints`` (list of points), one width per segment."""
    for a, b, w in zip(joints[:-1], joints[1:], widths):
        p.rod(a, b, w, kind)


def swing(origin, length, forward, sideways=0.0):
    """End point of a limb hanging from ``origin``, swung forward (-y) and out (+x) by angles."""
    return (
        origin[0] + length * math.sin(sideways),
        origin[1] - length * math.sin(forward) * math.cos(sideways),
        origin[2] - length * math.cos(forward) * math.cos(sideways),
    )


@family("character", (8, 20), weight=1.6)
def humanoid(rng, budget):
    u = rng.uniform
    p = Parts()
    H = u(1.5, 1.9)
    blocky = rng.random() < 0.45
    body_kind = CUBOID if blocky else ELLIPSOID
    limb_kind = CUBOID if blocky else CYLINDER
    leg_len, torso, head = H * 0.47, H * 0.3, H * 0.13
    sw, lw = H * u(0.2, 0.26), H * 0.07
    hip = leg_len
    p.add(body_kind, (0, 0, hip + torso / 2), (sw / 2, sw * 0.3, torso / 2))
    p.add(body_kind if rng.random() < 0.6 else CUBOID, (0, 0, hip + torso + head * 0.6), (head * 0.42, head * 0.45, head / 2))
    detail = budget > 10
    if detail:
        p.cyl((0, 0, hip + torso + 0.02), lw * 0.35, 0.08)  # neck
    for side in (1, -1):
        f, o = u(-0.5, 0.5), side * u(0.05, 0.35)
        shoulder = (side * (sw / 2 + lw * 0.3), 0, hip + torso * 0.92)
        elbow = swing(shoulder, H * 0.17, f, o)
        wrist = swing(elbow, H * 0.16, f + u(0.0, 0.8), o)
        limb(p, [shoulder, elbow, wrist] if detail else [shoulder, wrist], [lw * 0.8, lw * 0.7], limb_kind)
        if detail:
            p.add(body_kind, wrist, (lw * 0.45, lw * 0.35, lw * 0.55))
        f = u(-0.35, 0.35)
        top = (side * sw * 0.25, 0, hip)
        knee = swing(top, leg_len * 0.5, f, side * 0.04)
        ankle = swing(knee, leg_len * 0.45, f - u(0.0, 0.4), side * 0.04)
        limb(p, [top, knee, ankle] if detail else [top, ankle], [lw * 1.1, lw * 0.9], limb_kind)
        p.box((ankle[0], ankle[1] - 0.05, max(ankle[2] - 0.03, 0.03)), (lw, 0.25, 0.07))  # foot
    if budget > 16:
        p.box((0, 0, hip + 0.02), (sw * 0.85, sw * 0.32, 0.06))  # belt
        with p.mirror(0):
            p.ball((head * 0.15, -head * 0.42, hip + torso + head * 0.65), head * 0.12)  # eyes
        if rng.random() < 0.5:
            p.cyl((0, 0, hip + torso + head * 1.1), head * 0.55, 0.02)  # hat brim
            p.cyl((0, 0, hip + torso + head * 1.25), head * 0.4, head * 0.3)
    return p


@family("character", (14, 27), weight=1.3)
def robot(rng, budget):
    u = rng.uniform
    p = Parts()
    s = u(0.4, 2.5)  # toy to giant
    torso = (0.5 * s, 0.3 * s, 0.55 * s)
    wheeled = rng.random() < 0.3
    hip = 0.3 * s if wheeled else 0.6 * s
    p.box((0, 0, hip + torso[2] / 2), torso)
    hs = u(0.2, 0.32) * s
    p.box((0, 0, hip + torso[2] + hs / 2 + 0.04 * s), (hs * 1.1, hs, hs))
    p.cyl((0, 0, hip + torso[2] + 0.02 * s), 0.06 * s, 0.04 * s)  # neck
    with p.mirror(0):
        p.cyl((hs * 0.25, -hs / 2 - 0.01 * s, hip + torso[2] + hs * 0.6), hs * 0.12, 0.02 * s, (HALF_PI, 0, 0))  # eye
    if budget > 12:
        p.cyl((0, 0, hip + torso[2] + hs + 0.12 * s), 0.01 * s, 0.16 * s)  # antenna
        p.ball((0, 0, hip + torso[2] + hs + 0.2 * s), 0.05 * s)
    arm_k = CYLINDER if rng.random() < 0.6 else CUBOID
    for side in (1, -1):
        sh = (side * (torso[0] / 2 + 0.06 * s), 0, hip + torso[2] * 0.85)
        if budget > 16:
            p.ball(sh, 0.13 * s)  # shoulder joint
        el = swing(sh, 0.3 * s, u(-0.3, 0.6), side * u(0.05, 0.3))
        wr = swing(el, 0.28 * s, u(0.2, 1.2), side * 0.1)
        limb(p, [sh, el, wr], [0.08 * s, 0.07 * s], arm_k)
        if budget > 20:
            p.ball(el, 0.1 * s)
        p.box(wr, (0.08 * s, 0.1 * s, 0.08 * s))  # claw
    if wheeled:
        p.box((0, 0, hip * 0.7), (torso[0], torso[1] * 1.3, hip * 0.6))
        with p.mirror(0):
            p.cyl((torso[0] / 2 + 0.03 * s, 0, hip * 0.45), hip * 0.45, 0.08 * s, (0, HALF_PI, 0))
    else:
        with p.mirror(0):
            leg = (torso[0] * 0.3, 0, hip)
            p.box((leg[0], 0, hip / 2 + 0.04 * s), (0.14 * s, 0.14 * s, hip - 0.02 * s))
            p.box((leg[0], -0.04 * s, 0.03 * s), (0.18 * s, 0.28 * s, 0.06 * s))
            if budget > 24:
                p.cyl((leg[0], 0, hip * 0.5), 0.085 * s, 0.06 * s, (0, HALF_PI, 0))  # knee
    if budget > 28:
        p.box((0, -torso[1] / 2 - 0.01 * s, hip + torso[2] * 0.6), (torso[0] * 0.6, 0.02 * s, torso[2] * 0.4))  # chest panel
        for k in range(3):
            p.cyl((-0.1 * s + 0.1 * s * k, -torso[1] / 2 - 0.025 * s, hip + torso[2] * 0.3), 0.025 * s, 0.02 * s, (HALF_PI, 0, 0))
    return p


@family("character", (9, 17), weight=1.5)
def quadruped(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(0.4, 2.4)  # cat to horse
    body = (L * u(0.5, 0.65), L * u(0.2, 0.32), L * u(0.22, 0.32))  # along y, facing -y
    leg_h = L * u(0.3, 0.55)
    blocky = rng.random() < 0.35
    bk = CUBOID if blocky else ELLIPSOID
    lk = CUBOID if blocky else CYLINDER
    z = leg_h + body[2] * 0.35
    p.add(bk, (0, 0, z), (body[1] / 2, body[0] / 2, body[2] / 2))
    neck_top = (0, -body[0] / 2 - L * 0.08, z + L * u(0.12, 0.3))
    p.rod((0, -body[0] * 0.4, z + body[2] * 0.1), neck_top, body[1] * 0.45, lk)
    hd = L * u(0.14, 0.2)
    p.add(bk, (neck_top[0], neck_top[1] - hd * 0.3, neck_top[2]), (hd * 0.4, hd * 0.6, hd * 0.42))
    p.add(bk, (0, neck_top[1] - hd * 0.95, neck_top[2] - hd * 0.12), (hd * 0.22, hd * 0.35, hd * 0.22))  # snout
    lw = body[1] * u(0.22, 0.32)
    for front in (1, -1):
        for side in (1, -1):
            top = (side * body[1] * 0.3, -front * body[0] * 0.36, z)
            f = u(-0.35, 0.35)
            knee = swing(top, leg_h * 0.55, f, side * 0.03)
            foot = (knee[0], knee[1] + u(-0.05, 0.05) * L, lw * 0.35)
            if budget > 12:
                limb(p, [top, knee, foot], [lw, lw * 0.8], lk)
            else:
                p.rod(top, foot, lw, lk)
    tail_len = L * u(0.1, 0.45)
    p.rod((0, body[0] * 0.48, z + body[2] * 0.2), (0, body[0] * 0.48 + tail_len * 0.7, z + tail_len * u(-0.3, 0.7)), lw * 0.5, lk)
    if budget > 14:
        with p.mirror(0):
            p.add(bk, (hd * 0.25, neck_top[1] - hd * 0.1, neck_top[2] + hd * 0.45), (hd * 0.1, hd * 0.06, hd * 0.2), (0.0, 0.25, 0))  # ears
    if budget > 18:
        with p.mirror(0):
            p.ball((hd * 0.2, neck_top[1] - hd * 0.75, neck_top[2] + hd * 0.12), hd * 0.1)  # eyes
    return p


@family("character", (8, 12), weight=1.5)
def bird(rng, budget):
    u = rng.uniform
    p = Parts()
    L = u(0.12, 0.9)
    legs = L * u(0.15, 0.5)
    z = legs + L * 0.2
    p.ball((0, 0, z), (L * 0.35, L * 0.6, L * 0.38), (u(-0.3, 0.0), 0, 0))
    hd = L * u(0.2, 0.3)
    head = (0, -L * 0.32, z + L * 0.22)
    p.ball(head, hd)
    p.rod((0, head[1] - hd * 0.3, head[2]), (0, head[1] - hd * 0.3 - L * u(0.08, 0.25), head[2] - hd * 0.1), hd * 0.25, CYLINDER if rng.random() < 0.5 else CUBOID)
    spread = u(0.0, 1.2)
    wing = L * u(0.35, 0.8)
    with p.mirror(0):
        c = (L * 0.15 + wing / 2 * math.cos(spread), 0, z + L * 0.08 + wing / 2 * math.sin(spread))
        if rng.random() < 0.5:
            p.ball(c, (wing, L * 0.35, L * 0.05), (0, -spread, 0))
        else:
            p.box(c, (wing, L * 0.3, L * 0.03), (0, -spread, 0))
        p.rod((L * 0.06, 0, z - L * 0.15), (L * 0.06, -L * 0.03, 0.0), L * 0.025)  # legs
        if budget > 10:
            p.box((L * 0.06, -L * 0.06, 0.005), (L * 0.05, L * 0.12, 0.01))  # feet
    p.box((0, L * 0.38, z + L * 0.02), (L * 0.18, L * 0.3, L * 0.03), (-0.3, 0, 0))  # tail
    if budget > 12:
        with p.mirror(0):
            p.ball((hd * 0.35, head[1] - hd * 0.2, head[2] + hd * 0.12), hd * 0.2)
    return p


@family("character", (2, 14), weight=0.9)
def snowman(rng, budget):
    u = rng.uniform
    p = Parts()
    r = u(0.25, 0.5)
    z = 0.0
    balls = 3 if rng.random() < 0.7 else 2
    centres = []
    for i in range(balls):
        rr = r * (0.72 ** i)
        z += rr * (0.85 if i else 1.0)
        p.ball((0, 0, z), 2 * rr)
        centres.append((z, rr))
        z += rr * 0.85
    hz, hr = centres[-1]
    if budget > 4:
        p.cyl((0, 0, hz + hr * 0.9), hr * 0.9, 0.02)  # hat brim
        p.cyl((0, 0, hz + hr * 1.25), hr * 0.6, hr * 0.7)
        p.rod((0, -hr * 0.9, hz), (0, -hr * 1.6, hz - 0.02), hr * 0.12)  # carrot nose
    mz, mr = centres[-2]
    if budget > 8:
        with p.mirror(0):  # stick arms
            p.rod((mr * 0.8, 0, mz + mr * 0.2), (mr * 2.2, u(-0.2, 0.2) * mr, mz + mr * u(0.3, 1.0)), 0.025)
            p.ball((hr * 0.35, -hr * 0.85, hz + hr * 0.3), hr * 0.15)  # eyes
    if budget > 12:
        for k in range(3):
            p.ball((0, -mr * 0.97, mz + mr * (0.5 - 0.4 * k)), mr * 0.12)  # buttons
        p.cyl((0, 0, hz - hr * 0.75), hr * 0.85, hr * 0.25)  # scarf
    return p
