"""Everything after decoding, in the order that works: refine, symmetrize, complete, fuse, snap.

    from primitive_anything_addon.core.postprocess import postprocess
    assembly, info = postprocess(decoded, points, normals)      # model frame

1. ``detect_mirror`` on the input points (before anything moves);
2. ``refine`` (with pruning and merging) fits the decoded primitives to the points;
3. with a plane: ``symmetrize`` pairs the primitives, then ``refine(mirror=plane)`` polishes
   while keeping the pairs exact.  The symmetric answer is kept unless it fits clearly
   worse than the free one (then the plane was wrong for this abstraction) or its added
   mirror images take it over ``max_primitives``;
4. ``switch_kinds`` (kinds.py) gives a refined primitive another kind where that fits clearly
   better (the decoder's round top on a square table), mirror pairs together; the chosen
   answer, if not the decoded one, gets the same once more (completion fits a box to a
   bottle's neck unless a cylinder is clearly better), kept if it is worth no more;
5. ``complete`` adds primitives for parts of the input the assembly leaves uncovered
   (in mirror pairs when a plane is used), pruning what the additions make useless; and,
   started from nothing, builds a second answer from the points alone (``SCRATCH``): an
   undertrained decoder's answer can sit in a local minimum refinement cannot leave (one
   box over a table's top and legs), and the points often say more than the decoder; and a
   third from a box per flat panel the samples show (``BOARDS``, boards.py: completion alone
   covers a hollow bookshelf with one box, its shelves hidden inside);
6. ``fuse`` (fuse.py) makes one primitive of two pieces of one part in every answer
   (completion's stub under a chair's back post, a rear leg and its post on either side of
   the seat), mirror pairs with their images, where that pays for itself; then
   ``drop_sheets`` (sheets.py) makes every answer's films, primitives flattened to the scale
   floor after pruning (a disc on a bottle's shoulder), pay a primitive's price once more;
7. ``snap_contacts`` closes the small gaps quantization leaves, mirror pairs kept exact.
   With completion the answers are all snapped, the one with the least
   score + ``cost`` * count + ``FARTHEST_WEIGHT`` * largest gap kept (each primitive must
   pay for itself; those in a row of equal ones, rows.py, pay ``whole_cost``: a staircase's
   open treads are structure, not detail, and would otherwise lose to one slab); then
   ``split`` (split.py) cuts the kept answer's primitives that span
   several parts (one box over a seat and its legs) into one per part, where that lowers
   the same worth: nothing before it splits a primitive that covers its points; and
   ``solidify`` (solidify.py) makes solid primitives of touching plates that outline one
   part (an armchair's arm matched face by face), where that lowers it too.  Then the
   volume: with ``VOLUME_WEIGHT`` * (1 - volume IoU) (volume.py) added to every worth, the
   best other answer is finished the same way and takes the kept one's place if it is
   worth less (a blockout against a shell of plates that follows a rounded surface more
   closely; only finished, since the panel answer's plates are a shell until solidified).
   An answer that fills less than ``SHELL[0]`` of the inside loses outright to one that
   fills ``SHELL[1]`` (plates on a cone's or a pyramid's slopes);
8. last, the decoder's own parts, refined with no pruning or merging (``WHOLE``; when a plane
   is used, only if they are already in mirror pairs), compete with that choice at
   ``whole_cost`` per primitive, less than ``cost``: when the decoder is right its parts are
   the structure a person would block out (a fridge's doors, an aeroplane's wings, fin and engines),
   which the full price would merge into the few boxes the surface alone asks for; when it
   is wrong its misplaced parts fit worse than what refinement builds, and lose.
   (Given the true parts as its decoded answer, the pipeline keeps the count within 30% of
   the truth on 66% of the tuning objects with this step and on 48% without it.)
9. the kept answer's films pay once more (a change of kind or a split may flatten a part),
   and ``collapse_duplicates`` (overlap.py): two primitives that are one solid become one (a mirror
   pair that a change of kind made the same disc, which no pruning can halve), and a primitive
   that another holds whole goes (blades sunk just under a bottle's surface); last, the pieces
   of one bar, end to end, become one (``join_pieces``: a thin rod decoded as 16 boxes in a
   line, which refinement merges five at a time, and none with a plane).  Then, with
   ``SNAP_INSIDE`` (off: measured, not adopted), snapping once more, now closing only gaps (up to
   ``snapping.INSIDE_TOLERANCE`` wide) where all a part's extension sweeps is the input's
   inside (volume.Solid.contains): a bottle's neck stopping short of its body leaves a hole in the
   blockout and bares the body's cap, 0.19 from the bottle's surface.  After the choice, so
   that it changes no answer's chance, only the kept one's holes.
"""
from __future__ import annotations

import numpy as np

from . import progress
from .boards import MAX_BOARDS, board_boxes
from .canonical import canonicalize
from .complete import MAX_PRIMITIVES
from .complete import complete as complete_assembly
from .fit import score, score_and_gap
from .fuse import fuse
from .kinds import switch_kinds
from .overlap import collapse_duplicates, join_pieces
from .price import surcharge, unit
from .primitives import Assembly
from .refine import PRIMITIVE_COST, starting_point, subsample
from .refine import refine as refine_assembly
from .rows import row_members
from .sheets import drop_sheets
from .snapping import TOLERANCE as SNAP_TOLERANCE
from .snapping import snap_contacts
from .solidify import solidify
from .split import split
from .symmetry import detect_mirror, symmetrize
from .volume import Solid

SYMMETRY_SLACK = (1.05, 1e-3)  # keep the symmetric fit if score <= free * a + b
FARTHEST_WEIGHT = 0.15  # choosing between answers, the largest gap counts this much (HD)
SCRATCH = True  # let an abstraction built from the points alone compete (with completion)
BOARDS = True  # ... and one seeded with a box per flat panel (boards.py; with completion)
SWITCH = True  # let refined primitives change kind (kinds.py), before completion and after the choice
FUSE = True  # fuse two pieces of one part in every answer (fuse.py), before snapping
SHEETS = True  # drop primitives flattened to films that the fit alone wants (sheets.py), after fusing
SPLIT = True  # split the kept answer's primitives that span several parts (split.py; with completion)
SOLIDIFY = True  # ... and make solid primitives of touching plates that outline one part (solidify.py; with completion)
ROWS = True  # primitives in a row of equal ones (rows.py) pay ``whole_cost`` in the choice
VOLUME = True  # the choice between answers also weighs the input's volume each one misses or adds
# ... this much, as 1 - volume IoU (volume.py): a shell of plates over a rounded shape is not a blockout
# Last, snapping closes wider gaps through the input's inside (snapping.INSIDE_TOLERANCE).  Off: with the
# bundled decoder it changes 6 of the 160 tuning objects within noise (docs/experiments.md)
SNAP_INSIDE = False
VOLUME_WEIGHT = 0.04  # 0.02 while the inside was read from the nearest normal (docs/experiments.md)
# A shell is not a blockout: an answer that fills less than SHELL[0] of the input's inside loses
# to any that fills at least SHELL[1] of it (plates leaning on a cone or a pyramid, whose
# surface they follow better than any stack of solids can).  Where no answer fills SHELL[1]
# (thin walls, soups whose inside cannot be read) only VOLUME_WEIGHT speaks.  None: off.
SHELL = (0.2, 0.5)
SHELL_PENALTY = 1.0  # more than any answer's worth: the veto as a price
JOIN = True  # the pieces of one thin bar, end to end, become one at the end (overlap.join_pieces)
WHOLE = True  # let the decoded parts, kept whole, compete last at ``whole_cost`` (step 8; with completion)


def postprocess(assembly: Assembly, points, normals=None, *, refine=True, symmetry=True, snap=True,
                complete=True, strength=1.0, snap_tolerance=SNAP_TOLERANCE, prune=True, merge=True,
                max_primitives=MAX_PRIMITIVES, seed=0, measure=True, cost=PRIMITIVE_COST, whole_cost=None):
    """Refine, symmetrize, complete and snap a decoded assembly (model frame).

    points, normals : (m, 3) the input's outer-surface samples (normals may be None)
    complete : add primitives where the input is uncovered (part of refinement: needs refine)
    max_primitives : the result never has more primitives than this (symmetrizing is given
        up rather than exceed it; completion adds primitives up to it)
    measure : fill info["score"]; without it only the scoring the choices need is done, the
        rest is NaN
    cost : what one primitive is worth in score units (at strength 1): pruning, merging and
        completion minimize score + cost * count; a price.Price makes parts beyond its cap
        dearer (completion, splitting and the choice between answers heed it)
    whole_cost : the same for the decoded parts kept whole (step 8; default ``cost``)
    returns (Assembly, info) with info = {"mirror": plane dict or None, "score": (before,
    after), "primitives": (before, after), "completed": primitives completion added (net),
    "source": which answer was kept, "splits": splits kept in it (split.py), "solidified":
    plate groups made solid (solidify.py), "worth": {source:
    what the choice minimized}, "options": {source: Assembly}}
    """
    progress.stage("refine")
    points = np.asarray(points, dtype=np.float64)
    nan = float("nan")
    before = score(assembly, points, seed) if measure and len(assembly) and len(points) else nan
    a = decoded = canonicalize(assembly)
    plane = detect_mirror(points, normals, seed=seed) if symmetry and len(points) else None
    if refine and len(points):
        a = refine_assembly(a, points, normals, strength, seed, prune, merge, cost=unit(cost))
    if plane is not None and len(a):
        sym = _symmetric(a, plane, points, normals, strength, seed, max_primitives, polish=refine and len(points))
        if sym is None:
            plane = None
        else:
            free, tied = score(a, points, seed), score(sym, points, seed)
            if tied <= free * SYMMETRY_SLACK[0] + SYMMETRY_SLACK[1]:
                a = sym
            else:
                plane = None
    if SWITCH and refine and len(points) and strength > 0:
        a, _ = switch_kinds(a, points, normals, mirror=plane, seed=seed)
    options, sources = [a], ["decoded"]
    if complete and refine and len(points) and strength > 0:
        progress.stage("complete")
        done, report = complete_assembly(a, points, normals, mirror=plane, max_primitives=max_primitives, seed=seed,
                                         cost=cost * strength)
        if report["rounds"]:
            options.append(done), sources.append("completed")
        if SCRATCH:
            progress.stage("scratch")
            fresh, _ = complete_assembly(Assembly(), points, normals, mirror=plane, max_primitives=max_primitives,
                                         seed=seed, cost=cost * strength)
            if len(fresh):
                options.append(fresh), sources.append("scratch")
        if BOARDS:
            progress.stage("boards")
            panels = from_boards(points, normals, plane, strength=strength, seed=seed, prune=prune, merge=merge,
                                 max_primitives=max_primitives, cost=cost)
            if len(panels):
                options.append(panels), sources.append("boards")
    progress.stage("choose")
    few, few_normals = subsample(points, normals, seed)  # fusion and the choice need shape, not density
    sheeting = SHEETS and refine and len(points) and strength > 0
    unsheeted = lambda o: drop_sheets(o, few, few_normals, mirror=plane, cost=unit(cost) * strength,  # noqa: E731
                                      seed=seed)
    if FUSE and refine and len(points) and strength > 0:
        options = [fuse(o, few, few_normals, mirror=plane, cost=unit(cost) * strength, seed=seed)[0] for o in options]
    if sheeting:
        options = [unsheeted(o)[0] for o in options]
    unsnapped = list(options)
    if snap:
        options = [snap_contacts(o, snap_tolerance, mirror=plane) if len(o) else o for o in options]
    needed = measure or len(options) > 1
    judge = score_and_gap if len(options) > 1 else lambda o, p, s: (score(o, p, s), 0.0)
    sample = few if len(options) > 1 else points
    measured = [judge(o, sample, seed) if needed and len(o) and len(points) else (nan, nan) for o in options]
    scores = [m[0] for m in measured]
    row_cost = unit(cost) if whole_cost is None else whole_cost
    price = lambda o: _price(o, cost, row_cost) * strength  # noqa: E731
    worth = [s + price(o) + FARTHEST_WEIGHT * far for (s, far), o in zip(measured, options)]
    if any(len(o) <= max_primitives for o in options):  # an input over the limit loses to any within it
        worth = [w if len(o) <= max_primitives else np.inf for w, o in zip(worth, options)]
    finishing = complete and refine and len(points) and strength > 0 and len(options) > 1
    snapped = (lambda o: snap_contacts(o, snap_tolerance, mirror=plane)) if snap else None

    def weigh(o):
        """-> (score, worth) of an answer a step changed, as the list above weighs them."""
        s, far = judge(o, sample, seed)
        return s, s + price(o) + FARTHEST_WEIGHT * far

    def finish(i):
        """options[i] with completion's additions given their change of kind, then split and
        solidified where each pays.  -> (assembly, score, worth, {"splits": n, "solidified": n})"""
        a, after, w = options[i], scores[i], worth[i]
        done = {"splits": 0, "solidified": 0}
        if SWITCH and i > 0 and len(a):
            b, switched = switch_kinds(unsnapped[i], points, normals, mirror=plane, seed=seed)
            if switched:
                b = snapped(b) if snap else b
                s, wb = weigh(b)
                if wb <= w:
                    a, after, w = b, s, wb
        for key, on, step in (("splits", SPLIT, split), ("solidified", SOLIDIFY, solidify)):
            if not finishing or not on or len(a) == 0:
                continue
            b, done[key] = step(a, few, few_normals, mirror=plane, cost=cost * strength, gap_weight=FARTHEST_WEIGHT,
                                max_primitives=max_primitives, seed=seed, snap=snapped)
            if done[key]:
                a, (after, w) = b, weigh(b)
        return a, after, w, done

    pick = int(np.nanargmin(worth)) if len(options) > 1 and not np.isnan(worth).all() else 0
    progress.stage("finish")
    a, after, worth[pick], done = finish(pick)
    # The volume judges finished answers only: the panel answer's plates are a shell until
    # solidify makes them solid (an armchair's arms), so the surface picks first; another
    # answer that misses less volume (a smooth head's solid parts against a shell of plates)
    # then takes its place if it is worth less finished too.
    volume_on = VOLUME and VOLUME_WEIGHT and len(options) > 1 and few_normals is not None and len(few)
    solid = Solid(few, few_normals, seed) if volume_on else None
    hollow = lambda o: 0.0  # noqa: E731
    if solid is not None:  # finish() reads ``worth``, the surface's part of it
        fills = [solid.iou(a if i == pick else o) for i, o in enumerate(options)]
        hollow = _hollow_price(solid, max(fills))
        full = [w + hollow(fill=f) for w, f in zip(worth, fills)]
        rival = min((i for i in range(len(options)) if i != pick), key=lambda i: full[i], default=None)
        if rival is not None and full[rival] < full[pick]:
            b, s, w, b_done = finish(rival)
            full[rival] = w + hollow(b)
            if full[rival] < full[pick]:
                pick, a, after, done = rival, b, s, b_done
        worth = full
    source = sources[pick]
    # With a plane the parts are refined in their mirror pairs (Symmetry's promise holds), and
    # only an answer already in pairs competes: mirror images added to the decoder's parts are
    # not its parts (on the tuning objects they cost SC 0.002).  Checked before refining, which
    # would otherwise be spent on about half the symmetric inputs for nothing.
    if WHOLE and complete and refine and len(points) and strength > 0 and 0 < len(assembly) <= max_primitives \
            and len(options) > 1 and (plane is None or _in_pairs(decoded, plane)):
        progress.stage("whole")
        whole = refine_assembly(decoded, points, normals, strength, seed, prune=False, merge=False,
                                cost=unit(cost), mirror=plane)
        whole = unsheeted(whole)[0] if sheeting else whole
        whole = snapped(whole) if snap else whole  # same count, by the check
        s, far = judge(whole, sample, seed)
        options.append(whole), sources.append("whole")
        worth.append(s + row_cost * strength * len(whole) + hollow(whole) + FARTHEST_WEIGHT * far)
        if worth[-1] < worth[pick]:
            a, after, source = whole, s, "whole"
    if sheeting:  # the kept answer's last steps (a change of kind, a split) may flatten a part too
        b, flattened = unsheeted(a)
        if flattened:
            a = snapped(b) if snap else b
            after = score(a, points, seed) if measure else after
    a, collapsed = collapse_duplicates(a, plane, seed)
    if JOIN:
        a, joined = join_pieces(a, plane)
        collapsed += joined
    if collapsed:  # the union is nearly the same (overlap.SAME, HELD), its fit a little changed
        after = score(a, points, seed) if measure else after
    if SNAP_INSIDE and snap and refine and few_normals is not None and len(few) and len(a):
        # last: the kept answer's holes through the input's inside close (tolerance 0: those
        # alone, not a second plain pass)
        solid = Solid(few, few_normals, seed) if solid is None else solid
        a = snap_contacts(a, 0.0, mirror=plane, inside=solid.contains)
        after = score(a, points, seed) if measure else after
    info = {"mirror": None if plane is None else plane.to_dict(), "score": (before, after),
            "primitives": (len(assembly), len(a)), "completed": len(a) - len(options[0]), "source": source,
            **{key: 0 if source == "whole" else n for key, n in done.items()},
            "worth": dict(zip(sources, worth)), "options": dict(zip(sources, options))}
    return a, info


def _hollow_price(solid, best_fill):
    """What an answer pays for the input's volume it misses or adds: hollow(assembly) or
    hollow(fill=its volume IoU).  best_fill: the most any answer fills (SHELL's condition)."""
    veto = SHELL is not None and best_fill >= SHELL[1]

    def hollow(o=None, fill=None):
        fill = solid.iou(o) if fill is None else fill
        return VOLUME_WEIGHT * (1.0 - fill) + (SHELL_PENALTY if veto and fill < SHELL[0] else 0.0)

    return hollow


def from_boards(points, normals, plane=None, *, strength=1.0, seed=0, prune=True, merge=True,
                max_primitives=MAX_PRIMITIVES, cost=PRIMITIVE_COST):
    """An answer seeded with one box per board (boards.py), refined (symmetric about
    ``plane`` when one is given) and completed; empty when the input shows no boards."""
    seeded = board_boxes(points, normals, max_boards=min(MAX_BOARDS, max_primitives))
    if len(seeded) == 0:
        return seeded
    a = refine_assembly(seeded, points, normals, strength, seed, prune, merge, cost=unit(cost))
    if plane is not None and len(a):
        a = _symmetric(a, plane, points, normals, strength, seed, max_primitives)
        if a is None:
            return Assembly()
    if SWITCH:
        a, _ = switch_kinds(a, points, normals, mirror=plane, seed=seed)
    a, _ = complete_assembly(a, points, normals, mirror=plane, max_primitives=max_primitives, seed=seed,
                             cost=cost * strength)
    return a


def _price(a, cost, row_cost):
    """What ``a``'s primitives cost in the choice: ``row_cost`` each in a row (rows.py), ``cost`` the
    rest, and a price.Price's surcharge on those beyond its cap."""
    rows = int(row_members(a).sum()) if ROWS else 0
    return unit(cost) * (len(a) - rows) + row_cost * rows + surcharge(cost, len(a))


def _in_pairs(a, plane):
    """Whether refine(mirror=plane) keeps ``a``'s count: symmetrizing its start adds no mirror image."""
    return len(starting_point(a, plane)) == len(a)


def _symmetric(a, plane, points, normals, strength, seed, max_primitives, polish=True):
    """``a`` paired up about ``plane`` and (with ``polish``) refined keeping the pairs exact, or
    None when the added mirror images would break the size limit."""
    sym = symmetrize(a, plane)
    if len(sym) > max_primitives:
        return None
    return refine_assembly(sym, points, normals, strength, seed, mirror=plane) if polish else sym
