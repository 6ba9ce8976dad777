"""Phase: the layout -- where the scenario puts its bodies, against the table and the arm.

A scenario that checks clean otherwise can still describe a world the
simulator does not start in: a body beyond the table's edge (PyBullet drops it
on the floor), two bodies inside each other (the compiled problem says a pad is
`clear` while the simulator starts with the block on it), a pick target where
the arm's inverse kinematics cannot get (the run fails with "target ...
unreachable").  These are checked on the nominal layout (`cpsdsl.layout`) in
the original world and under every novelty.

In the original world a body off the table and overlapping bodies are errors;
what the scenario may mean (a body beyond the arm's reach or envelope, a
footprint over the edge) is a warning.  A novelty may mean to put a body off
the table (that is its point, perhaps): under a novelty only overlaps stay
errors.  A problem the original world has already is not repeated for each
novelty.  `cpsdsl check --strict` makes warnings errors.
"""

from __future__ import annotations

from dataclasses import dataclass

from ... import catalog, layout
from ... import model as m
from ...relations import REACH_M
from .context import Checker


@dataclass(frozen=True)
class Issue:
    key: tuple  # what it is about, to tell the original world's from a novelty's
    span_of: str  # the entity or location it is reported at (the novelty's name under a novelty)
    message: str
    hint: str | None = None
    error: bool = False  # an error in the original world
    always: bool = False  # an error under a novelty too


def check_layout(ck: Checker) -> None:
    """Every world of the scenario laid out and checked (only once the model is whole)."""
    if ck.diags or not ck.is_scenario:
        return
    model = ck.model()
    spans = {e.name: _located(e.span) for e in model.entities} | {n: ck.first[("object", n)] for n in ck.locations}
    original = issues(model)
    for i in original:
        (ck.error if i.error else ck.warn)(spans[i.span_of], i.message, hint=i.hint)
    seen = {i.key for i in original}
    for nov in model.novelties:
        for i in issues(model.world(nov.name)):
            if i.key not in seen:
                (ck.error if i.always else ck.warn)(_located(nov.span), f"under novelty `{nov.name}`, {i.message}",
                                                    hint=i.hint)


def _located(span: m.Span | None) -> m.Span:
    """The span of a part of the model the checker built from source, which gives every part one
    (a Model built in Python has none, and is not laid out here)."""
    assert span is not None
    return span


def issues(model: m.Model) -> list[Issue]:
    """What is wrong with one world's layout, entity by entity (sorted, so reports are stable)."""
    poses = layout.nominal_poses(model)
    t = model.table
    edges = f"the table top spans x {t.x - t.sx / 2:g}..{t.x + t.sx / 2:g}, y {t.y - t.sy / 2:g}..{t.y + t.sy / 2:g} m"
    out: list[Issue] = []
    for e in sorted(model.entities, key=lambda e: e.name):
        p = poses[e.name]
        if p.support == "floor":
            out.append(Issue(("off", e.name), e.name, f"`{e.name}` stands at ({p.x:g}, {p.y:g}), off the table: "
                             "it starts on the floor", hint=edges, error=True))
            continue
        if p.support == "table":
            over = _overhang(model, e, p)
            if over > layout.OVERLAP_TOL_M:
                out.append(Issue(("over", e.name), e.name, f"`{e.name}` overhangs the table's edge by {over:.3f} m",
                                 hint=edges))
        out.extend(_reach(model, e, p))
    for a, b, depth in layout.overlaps(model):
        out.append(Issue(("overlap", a, b), a, f"`{a}` and `{b}` overlap by {depth:.3f} m: the simulator would start "
                         "them inside each other", hint="move one of them, or stand one `on` the other",
                         error=True, always=True))
    for loc in model.locations:
        d, _ = layout.polar(model, loc.x, loc.y)
        if not layout.on_table(model, loc.x, loc.y):
            out.append(Issue(("loc-off", loc.name), loc.name, f"location `{loc.name}` is off the table", hint=edges))
        elif d > REACH_M:
            out.append(Issue(("loc-far", loc.name), loc.name, f"location `{loc.name}` is {d:.2f} m from the arm's base, "
                             f"beyond its reach ({REACH_M:g} m)"))
    return out


def _overhang(model: m.Model, e: m.Entity, pose: layout.Pose) -> float:
    """How far (m) the entity's footprint reaches past the table's edge (0 if not)."""
    (x0, y0, _), (x1, y1, _) = layout.aabb(e, pose)
    t = model.table
    return max(0.0, t.x - t.sx / 2 - x0, x1 - t.x - t.sx / 2, t.y - t.sy / 2 - y0, y1 - t.y - t.sy / 2)


def _reach(model: m.Model, e: m.Entity, p: layout.Pose) -> list[Issue]:
    """The entity beyond `within_reach`, or outside the envelope of a skill an action may run on it."""
    d, bearing = layout.polar(model, p.x, p.y)
    if d > REACH_M:
        return [Issue(("far", e.name), e.name, f"`{e.name}` is {d:.2f} m from the arm's base, beyond its reach "
                      f"({REACH_M:g} m): `within_reach` is false of it")]
    out = []
    for kind, actions in sorted(_uses(model, e).items()):
        window = layout.envelope("grasp" if kind == "place" else kind, model, p.x, p.y)
        if window is None or not window[0] <= d <= window[1]:
            where = "behind the arm" if window is None else f"{window[0]:g}..{window[1]:g} m at that bearing"
            verb = "push" if kind == "push" else "grasp"
            out.append(Issue((kind, e.name), e.name, f"`{e.name}` is {d:.2f} m from the arm's base at a bearing of "
                             f"{bearing:.0f} deg, outside where the arm can {verb} ({where}): "
                             f"{', '.join(actions)} on it would fail with \"target unreachable\"",
                             hint="docs/language.md, \"The arm's envelope\", has the measured envelope"))
    return out


def _uses(model: m.Model, e: m.Entity) -> dict[str, list[str]]:
    """Envelope kind -> the actions whose skill must reach this entity in that way (by the types of
    the parameters bound to the skill's roles)."""
    out: dict[str, list[str]] = {}
    for a in model.actions:
        reach = catalog.SKILLS[a.controller.skill].reach
        types = {p.name: p.type for p in a.params}
        for role, param in a.controller.roles:
            kind = reach.get(role)
            if kind and not (kind == "grasp" and e.static) and model.is_subtype(e.type, types[param]):
                out.setdefault(kind, [])
                if f"`{a.name}`" not in out[kind]:
                    out[kind].append(f"`{a.name}`")
    return out
