"""The parser: every grammar construct, text -> AST, with spans and precedence."""

from __future__ import annotations


import pytest

from cpsdsl.lang import ast
from cpsdsl.lang.parse import MAX_NESTING, parse_text, split_items
from cpsdsl.model import Span
from conftest import ROOT

pytestmark = pytest.mark.unit

SHIPPED = sorted((ROOT / "scenarios").glob("*.cps")) + [ROOT / "domains" / "kitchen.cpsd"]


def items(text: str) -> tuple:
    module, diags = parse_text(text, "t.cps")
    assert diags == [], [d.render(text) for d in diags]
    return module.items


def one(text: str):
    got = items(text)
    assert len(got) == 1, got
    return got[0]


def g(text: str):
    """The grounding AST of `predicate p(o: item) := TEXT`."""
    return one(f"predicate p(o: item) := {text}").grounding


def names(xs) -> tuple[str, ...]:
    return tuple(x.value for x in xs)


def call(node) -> tuple:
    """A GCallA as (name, args) with plain values."""
    assert isinstance(node, ast.GCallA), node
    return node.name.value, tuple(a.value for a in node.args)


# ---- shipped files -----------------------------------------------------------


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_files_parse_clean(path):
    module, diags = parse_text(path.read_text(encoding="utf-8"), path.name)
    assert diags == []
    assert module.header is not None
    assert module.header.kind == ("domain" if path.suffix == ".cpsd" else "scenario")
    assert module.header.name.value == path.stem


# ---- headers, use, types --------------------------------------------------------


def test_headers_and_use():
    got = items("scenario burner\nuse kitchen\nuse extra_stuff\n")
    assert isinstance(got[0], ast.Header) and got[0].kind == "scenario" and got[0].name.value == "burner"
    assert [u.name.value for u in got if isinstance(u, ast.Use)] == ["kitchen", "extra_stuff"]
    assert got[1].name.span == Span("t.cps", 2, 5)
    d = one("domain kitchen")
    assert d.kind == "domain" and d.name.value == "kitchen"


def test_module_properties():
    module, _ = parse_text("domain d\nuse a\ntype t\nuse b\n", "m.cpsd")
    assert module.header.name.value == "d"
    assert [u.name.value for u in module.uses] == ["a", "b"]
    empty, diags = parse_text("", "e.cps")
    assert empty.items == () and empty.header is None and diags == []


def test_types_with_and_without_parent():
    a, b = items("type item\ntype container : item\n")
    assert a.name.value == "item" and a.parent is None
    assert b.name.value == "container" and b.parent.value == "item"
    assert b.parent.span == Span("t.cps", 2, 18)


# ---- predicates and groundings ------------------------------------------------------


def test_predicate_params_and_spans():
    p = one("predicate at(o: item, l: location) := near(o, l, 0.05)")
    assert p.name.value == "at" and p.name.span == Span("t.cps", 1, 11)
    assert [(x.name.value, x.type.value) for x in p.params] == [("o", "item"), ("l", "location")]
    assert call(p.grounding) == ("near", ("o", "l", 0.05))
    assert isinstance(p.grounding.args[2], ast.Number)


def test_predicate_without_params():
    p = one("predicate always() := true")
    assert p.params == () and isinstance(p.grounding, ast.GConstA) and p.grounding.value is True
    assert one("predicate never() := false").grounding.value is False


@pytest.mark.parametrize(
    "text, expected",
    [
        ("near(o, loc_a, 0.05)", ("near", ("o", "loc_a", 0.05))),
        ("resting_on(o, table)", ("resting_on", ("o", "table"))),
        ("above(o, cup)", ("above", ("o", "cup"))),
        ("touching(o, robot)", ("touching", ("o", "robot"))),
        ("inside(o, workspace)", ("inside", ("o", "workspace"))),
        ("within_reach(o)", ("within_reach", ("o",))),
        ("visible(o)", ("visible", ("o",))),
        ("lifted(o, 0.03)", ("lifted", ("o", 0.03))),
        ("moved(o, 2e-2)", ("moved", ("o", 0.02))),
    ],
)
def test_each_builtin_relation_parses_as_a_call(text, expected):
    assert call(g(text)) == expected


@pytest.mark.parametrize("op", ["<", "<=", ">", ">="])
@pytest.mark.parametrize(
    "measure, args",
    [("joint(o, plunger)", ("o", "plunger")), ("distance(o, loc_a)", ("o", "loc_a")), ("height(o)", ("o",))],
)
def test_each_measure_with_each_comparison(measure, args, op):
    node = g(f"{measure} {op} -0.5")
    assert isinstance(node, ast.GCompareA)
    assert node.call.name.value == measure.split("(")[0]
    assert tuple(a.value for a in node.call.args) == args
    assert node.op == op and node.value.value == -0.5


def test_and_or_not_precedence():
    # not binds tighter than and, and tighter than or
    node = g("not a(o) and b(o) or c(o)")
    assert isinstance(node, ast.GOrA) and len(node.items) == 2
    left, right = node.items
    assert isinstance(left, ast.GAndA)
    assert isinstance(left.items[0], ast.GNotA) and call(left.items[0].body) == ("a", ("o",))
    assert call(left.items[1]) == ("b", ("o",))
    assert call(right) == ("c", ("o",))


def test_parentheses_group():
    node = g("not (a(o) or b(o)) and c(o)")
    assert isinstance(node, ast.GAndA)
    inner = node.items[0]
    assert isinstance(inner, ast.GNotA) and isinstance(inner.body, ast.GOrA)


def test_chains_are_flat():
    node = g("a(o) and b(o) and c(o) and d(o)")
    assert isinstance(node, ast.GAndA) and [call(i)[0] for i in node.items] == ["a", "b", "c", "d"]
    node = g("a(o) or b(o) or c(o)")
    assert isinstance(node, ast.GOrA) and len(node.items) == 3


def test_latched_applies_to_one_operand():
    node = g("latched lifted(o, 0.03) and visible(o)")
    assert isinstance(node, ast.GAndA)
    assert isinstance(node.items[0], ast.GLatchedA) and call(node.items[0].body)[0] == "lifted"
    assert node.items[0].span == Span("t.cps", 1, 25)
    whole = g("latched (shaken(o) and not covered(o))")
    assert isinstance(whole, ast.GLatchedA) and isinstance(whole.body, ast.GAndA)


def test_latched_measure_comparison():
    node = g("latched joint(b, plunger) >= 0.004")
    assert isinstance(node, ast.GLatchedA) and isinstance(node.body, ast.GCompareA)
    assert node.body.value.value == 0.004


def test_exists_and_forall_extend_to_the_right():
    node = g("exists h: heater . on_burner(o, h) and powered(h)")
    assert isinstance(node, ast.GQuantA) and node.kind == "exists"
    assert node.var.name.value == "h" and node.var.type.value == "heater"
    assert isinstance(node.body, ast.GAndA) and len(node.body.items) == 2
    node = g("forall k: lid . exists j: lid . touching(k, j)")
    assert node.kind == "forall" and node.body.kind == "exists"
    assert call(node.body.body) == ("touching", ("k", "j"))


def test_quantifier_after_not_and_and():
    node = g("not exists k: lid . resting_on(k, o) and visible(k)")
    assert isinstance(node, ast.GNotA) and isinstance(node.body, ast.GQuantA)
    assert isinstance(node.body.body, ast.GAndA)  # the body took the `and`
    node = g("visible(o) and exists k: lid . resting_on(k, o)")
    assert isinstance(node, ast.GAndA) and isinstance(node.items[1], ast.GQuantA)
    node = g("(exists k: lid . resting_on(k, o)) and visible(o)")
    assert isinstance(node, ast.GAndA) and isinstance(node.items[0], ast.GQuantA)
    node = g("latched forall k: lid . visible(k)")
    assert isinstance(node, ast.GLatchedA) and node.body.kind == "forall"


def test_predicate_spanning_lines_with_comments():
    text = "predicate covered(o: item) :=   # nothing rests on it\n    exists k: lid .\n      resting_on(k, o)  # k on o\n"
    p = one(text)
    assert call(p.grounding.body) == ("resting_on", ("k", "o"))
    assert p.grounding.body.name.span == Span("t.cps", 3, 7)


# ---- actions and controllers -----------------------------------------------------------


def test_action_with_continuous_specs_and_units():
    a = one(
        """action push(o: item, from: location)
  controller push(target = o) {
    rate               = 7.0 cm/s in [1.0, 150.0]    # end-effector speed
    orientation        = 0 deg    in [0, 180]
    movement_magnitude = 0.13     in [0.01, 0.3]
  }
  pre at(o, from)
  eff not at(o, from)
"""
    )
    assert a.name.value == "push" and names(p.name for p in a.params) == ("o", "from")
    c = a.controller
    assert c.skill.value == "push" and [(r.value, p.value) for r, p in c.roles] == [("target", "o")]
    rate, orient, mag = c.params
    assert (rate.name.value, rate.kind, rate.default.value, rate.unit.value, rate.lower.value, rate.upper.value) == (
        "rate", "continuous", 7.0, "cm/s", 1.0, 150.0)
    assert orient.unit.value == "deg" and orient.default.value == 0
    assert mag.unit is None and mag.choices == ()
    assert rate.unit.span == Span("t.cps", 3, 30)
    assert [(lit.predicate.value, names(lit.args), lit.positive) for lit in a.pre] == [("at", ("o", "from"), True)]
    assert [(lit.predicate.value, names(lit.args), lit.positive) for lit in a.eff] == [("at", ("o", "from"), False)]


def test_action_with_discrete_spec():
    a = one("action grip(o: item) controller grip(target = o) { mode = pinch of {pinch, power, hook} }")
    (spec,) = a.controller.params
    assert spec.kind == "discrete" and spec.default.value == "pinch"
    assert names(spec.choices) == ("pinch", "power", "hook")
    assert spec.lower is None and spec.upper is None and spec.unit is None


def test_action_without_parameters_or_pre_or_eff():
    a = one("action idle() controller wait")
    assert a.params == () and a.controller.roles == () and a.controller.params == ()
    assert a.pre == () and a.eff == ()
    b = one("action idle2() controller wait() {}")
    assert b.controller.roles == () and b.controller.params == ()


def test_action_with_several_roles_and_literals():
    a = one(
        "action cover_obj(c: container, k: lid, h: heater)\n"
        "  controller pick_place(object = k, onto = c)\n"
        "  pre on_burner(c, h) and not covered(c) and reachable(k)\n"
        "  eff covered(c) and not free(k)\n"
    )
    assert [(r.value, p.value) for r, p in a.controller.roles] == [("object", "k"), ("onto", "c")]
    assert [(lit.predicate.value, lit.positive) for lit in a.pre] == [
        ("on_burner", True), ("covered", False), ("reachable", True)]
    assert [(lit.predicate.value, lit.positive) for lit in a.eff] == [("covered", True), ("free", False)]


def test_eff_without_pre():
    a = one("action cook(c: container) controller wait eff cooking(c)")
    assert a.pre == () and a.eff[0].predicate.value == "cooking"


def test_keywords_stay_usable_as_names():
    # `at`, `on`, `location`, `static`, `mass`, `table` are keywords somewhere, names elsewhere
    p = one("predicate on(a: item, location: location) := resting_on(a, table)")
    assert p.name.value == "on" and p.params[1].name.value == "location"
    t = one("type static : mass")
    assert t.name.value == "static" and t.parent.value == "mass"
    e = one("entity at : item box(1, 1, 1) at at")
    assert e.name.value == "at" and e.props[0].value.value == "at"


# ---- the world ---------------------------------------------------------------------------


def test_robot_with_and_without_position():
    r = one("robot panda at (0.0, -0.1)")
    assert r.name.value == "panda" and [n.value for n in r.at] == [0.0, -0.1]
    assert one("robot panda").at is None


def test_table_with_every_property():
    t = one("table at (0.55, 0.0) size (0.9, 0.8) height 0.625 friction 0.5")
    got = {key: tuple(n.value for n in nums) for key, nums, _ in t.props}
    assert got == {"at": (0.55, 0.0), "size": (0.9, 0.8), "height": (0.625,), "friction": (0.5,)}
    assert [span.col for _, _, span in t.props] == [7, 22, 38, 51]
    assert one("table").props == ()


def test_location_and_region():
    loc = one("location loc_c = (0.45, -0.20)")
    assert loc.name.value == "loc_c" and [n.value for n in loc.coord] == [0.45, -0.2]
    reg = one("region workspace = (0.2, -0.4) .. (0.9, 0.4)")
    assert reg.name.value == "workspace"
    assert [n.value for n in reg.lo] == [0.2, -0.4] and [n.value for n in reg.hi] == [0.9, 0.4]


def test_entity_with_every_property_and_placement():
    e = one(
        "entity cup : container cylinder(r=0.035, h=0.08) mass 1.0 friction 0.9 restitution 0.1 "
        "color blue color (0.1, 0.2, 0.3, 0.5) static at loc_a at (0.5, 0.1) on plate"
    )
    assert e.name.value == "cup" and e.type.value == "container"
    assert e.shape.kind.value == "cylinder"
    assert [(k.value, n.value) for k, n in e.shape.args] == [("r", 0.035), ("h", 0.08)]
    keys = [p.key for p in e.props]
    assert keys == ["mass", "friction", "restitution", "color_name", "color_rgb", "static", "at_location", "at_xy", "on"]
    by = {p.key: p.value for p in e.props}
    assert by["mass"].value == 1.0 and by["friction"].value == 0.9 and by["restitution"].value == 0.1
    assert by["color_name"].value == "blue"
    assert [n.value for n in by["color_rgb"]] == [0.1, 0.2, 0.3, 0.5]
    assert by["static"] is None
    assert by["at_location"].value == "loc_a" and [n.value for n in by["at_xy"]] == [0.5, 0.1]
    assert by["on"].value == "plate"


def test_shape_positional_and_keyword_sizes():
    e = one("entity b : item box(0.09, 0.09, sz=0.02) on cup")
    assert [(k.value if k else None, n.value) for k, n in e.shape.args] == [(None, 0.09), (None, 0.09), ("sz", 0.02)]
    btn = one("entity btn : button button(0.06) static at loc_d")
    assert btn.shape.kind.value == "button" and btn.shape.args[0][1].value == 0.06


# ---- problem ---------------------------------------------------------------------------------


def test_init_with_several_facts():
    i = one("init covered(cup), at(cover, loc_a), powered(burner)")
    assert [(f.predicate.value, names(f.args), f.positive) for f in i.facts] == [
        ("covered", ("cup",), True), ("at", ("cover", "loc_a"), True), ("powered", ("burner",), True)]


def test_goal_with_negation_and_conjunction():
    gl = one("goal cooking(cup) and not at(cover, loc_a)")
    assert [(lit.predicate.value, names(lit.args), lit.positive) for lit in gl.literals] == [
        ("cooking", ("cup",), True), ("at", ("cover", "loc_a"), False)]


# ---- novelties and jitter ------------------------------------------------------------------------


def test_novelty_with_every_change_kind():
    n = one(
        """novelty everything "all kinds # of change" {
  cover.mass = 6.0
  cover.friction *= 10
  add entity weight : item box(0.05, 0.05, 0.05) mass 2.0 on cover
  remove l_btn
  redefine powered(h: heater) := latched pressed(r_btn)
  controller push.rate = 2.5
  controller shake.movement_magnitude *= 0.5
}"""
    )
    assert n.name.value == "everything" and n.description == "all kinds # of change"
    kinds = [type(c).__name__ for c in n.changes]
    assert kinds == ["SetPropA", "SetPropA", "AddEntityA", "RemoveEntityA", "RedefineA",
                     "ControllerChangeA", "ControllerChangeA"]
    set_, scale, add, rm, redef, pin, cscale = n.changes
    assert (set_.entity.value, set_.prop.value, set_.value.value, set_.scale) == ("cover", "mass", 6.0, False)
    assert (scale.prop.value, scale.value.value, scale.scale) == ("friction", 10.0, True)
    assert add.entity.name.value == "weight" and add.entity.props[-1].key == "on"
    assert rm.name.value == "l_btn"
    assert redef.name.value == "powered" and redef.params[0].type.value == "heater"
    assert isinstance(redef.grounding, ast.GLatchedA)
    assert (pin.action.value, pin.param.value, pin.value.value, pin.scale) == ("push", "rate", 2.5, False)
    assert (cscale.action.value, cscale.param.value, cscale.scale) == ("shake", "movement_magnitude", True)


def test_empty_novelty():
    n = one('novelty nothing "no change at all" {}')
    assert n.changes == () and n.description == "no change at all"


def test_jitter_absolute_and_percent():
    a, b = items("jitter cup.x +- 0.01\njitter cover.mass +- 10 %\n")
    assert (a.entity.value, a.prop.value, a.amount.value, a.percent) == ("cup", "x", 0.01, False)
    assert (b.entity.value, b.prop.value, b.amount.value, b.percent) == ("cover", "mass", 10.0, True)


# ---- layout, comments, numbers ----------------------------------------------------------------------


def test_numbers_in_every_notation():
    loc = one("location l = (-0.5, +2)")
    assert [n.value for n in loc.coord] == [-0.5, 2.0]
    loc = one("location l = (1e-3, 2.5E2)")
    assert [n.value for n in loc.coord] == [0.001, 250.0]


def test_layout_free_and_comments_ignored():
    a = items("# header comment\nscenario s   # trailing\n\n\n   use    kitchen\n")
    b = items("scenario s\nuse kitchen")
    strip = [(type(i).__name__, i.name.value) for i in a]
    assert strip == [(type(i).__name__, i.name.value) for i in b]
    # an item may span lines, and several items may share a line
    got = items("type a type b : a\nlocation l =\n  (1,\n   2)")
    assert [type(i).__name__ for i in got] == ["TypeDecl", "TypeDecl", "LocationA"]
    assert got[2].coord[1].span == Span("t.cps", 4, 4)


def test_split_items_cuts_at_top_level_keywords_only():
    text = 'scenario s\nnovelty n "d" {\nremove x\n}\ngoal a()\n  goal inside()\n'
    pieces = split_items(text)
    assert [n for n, _ in pieces] == [1, 2, 5]
    # a keyword at the start of a line inside braces does not start an item
    assert "remove x" in pieces[1][1]


def test_syntax_errors_in_separate_items_are_all_reported():
    text = "scenario s\ntype a :\ntype b\nlocation l = (1, 2\ngoal ok()\n"
    module, diags = parse_text(text, "t.cps")
    assert [(d.line, d.col, d.message) for d in diags] == [
        (2, 9, "this item is incomplete"), (4, 19, "this item is incomplete")]
    assert diags[0].hint == "line 3 starts a new item (`type`)"
    # the items that parsed are kept, with their true line numbers
    kept = [(type(i).__name__, i.name.value if hasattr(i, "name") else None) for i in module.items]
    assert ("Header", "s") in kept and ("TypeDecl", "b") in kept
    goal = [i for i in module.items if isinstance(i, ast.GoalDecl)][0]
    assert goal.literals[0].predicate.span.line == 5


def test_nesting_limit_is_a_diagnostic():
    deep = "(" * (MAX_NESTING + 1) + "visible(o)" + ")" * (MAX_NESTING + 1)
    _, diags = parse_text(f"predicate p(o: item) := {deep}", "t.cps")
    assert len(diags) == 1 and diags[0].message == "this item is nested too deeply"
    ok = "(" * (MAX_NESTING - 2) + "visible(o)" + ")" * (MAX_NESTING - 2)
    assert isinstance(g(ok), ast.GCallA)


def test_keywords_inside_a_description_are_not_nesting():
    text = 'novelty n "' + "not " * (MAX_NESTING + 5) + '((((" {}'
    assert one(text).description.startswith("not not")


def test_positions_deep_into_a_long_file():
    # each item is parsed on its own with the lexer's line counter set to its first line
    text = "domain d\n" + "".join(f"type t{i}\n" for i in range(3000)) + "type broken :\n" + "type after : t1\n"
    module, diags = parse_text(text, "big.cpsd")
    assert [(d.line, d.col, d.message) for d in diags] == [(3002, 14, "this item is incomplete")]
    after = module.items[-1]
    assert after.name.value == "after" and after.parent.span == Span("big.cpsd", 3003, 14)


def test_crlf_and_tabs():
    crlf = items("scenario s\r\nuse kitchen\r\nlocation\tl = (1,\r\n  2)\r\n")
    assert [type(i).__name__ for i in crlf] == ["Header", "Use", "LocationA"]
    assert crlf[2].name.span == Span("t.cps", 3, 10) and crlf[2].coord[1].span == Span("t.cps", 4, 3)
    text = "scenario s\r\ngoal a(b\r\n"
    _, diags = parse_text(text, "t.cps")
    assert diags[0].render(text).splitlines()[:3] == [
        "t.cps:2:9: error: unexpected end of file", "    goal a(b", "            ^"]
