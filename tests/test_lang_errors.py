"""Bad inputs: the exact diagnostics, several in one pass, exit codes, pathological files.

Each case lays its files out in a fresh folder (with a copy of `domains/`, so
`use kitchen` resolves), runs the checker from there, and compares every
diagnostic -- its `file:line:col: error: message` line and its `expected` and
`hint` lines -- with what is written here.  The source excerpt and caret are
checked separately (`test_rendering_with_source_and_caret`).
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

from cpsdsl.lang import LangError, load
from conftest import ROOT, main_in_process

pytestmark = pytest.mark.unit

SHIPPED = sorted((ROOT / "scenarios").glob("*.cps"))
TIMEOUT_S = 60

# The start of most scenario cases: a small kitchen world (5 lines).
W = """scenario s
use kitchen
location loc_a = (0.5, 0.0)
entity cup : container cylinder(r=0.035, h=0.08) mass 1.0 at loc_a
entity cover : lid box(0.09, 0.09, 0.02) on cup
"""


def diagnose(files: dict[str, str]) -> LangError:
    for name, text in files.items():
        Path(name).write_text(text, encoding="utf-8")
    main = next((f for f in files if f.endswith(".cps")), next(iter(files)))
    with pytest.raises(LangError) as e:
        load(main)
    return e.value


def shown(err: LangError) -> list[str]:
    """Every diagnostic's lines without the source excerpt and caret (those are indented by 4)."""
    return [line for d in err.diagnostics for line in d.render(None).splitlines()]


CASES = [
    pytest.param(
        {'s.cps': W + 'entity Bowl : container box(0.1, 0.1, 0.1) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:8: error: unexpected `Bowl`',
            '  expected a name',
            '  hint: names are written in lower case (PDDL is case-insensitive)',
        ],
        id='upper',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) = visible(o)\n'},
        [
            'm.cpsd:3:22: error: unexpected `=`',
            '  expected `:=`',
            "  hint: a predicate's grounding is introduced with `:=`",
        ],
        id='eq_for_define',
    ),
    pytest.param(
        {'s.cps': W + 'goal at(cup, loc_a'},
        [
            's.cps:6:19: error: unexpected end of file',
            '  expected `)` or `,`',
            '  hint: the last item is incomplete',
        ],
        id='eof_paren',
    ),
    pytest.param(
        {'s.cps': W + 'goal at(cup, loc_a) or covered(cup)\n'},
        [
            's.cps:6:21: error: unexpected `or`',
            '  expected a new item (`domain`, `scenario`, `use`, `type`, `predicate`, `action`, ...), the end of the file or `and`',
            '  hint: a goal, `pre` or `eff` is a conjunction: join its literals with `and` (`or` is for groundings)',
        ],
        id='or_in_goal',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n { cup.mass = 2 }\n'},
        [
            's.cps:7:11: error: unexpected `{`',
            '  expected a quoted description ("...")',
        ],
        id='no_description',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "heavier { cup.mass = 2 }\n'},
        [
            's.cps:7:11: error: unexpected character `"`',
            '  expected a quoted description ("...")',
        ],
        id='unterminated',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nlocation\n'},
        [
            's.cps:7:9: error: unexpected end of file',
            '  expected a name',
            '  hint: the last item is incomplete',
        ],
        id='eof_item',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, 0.1, 0.1) mass 1.2.3 at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:52: error: unexpected `.3`',
            '  expected a new item (`domain`, `scenario`, `use`, `type`, `predicate`, `action`, ...), the end of the file, `at`, `color`, `friction`, `joint`, `mass`, `on`, `restitution`, `static` or `yaw`',
        ],
        id='bad_number',
    ),
    pytest.param(
        {'s.cps': W + 'location 3rd = (0.1, 0.2)\ngoal cooking(cup)\n'},
        [
            's.cps:6:10: error: unexpected `3`',
            '  expected a name',
        ],
        id='number_name',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\x00\n'},
        [
            "s.cps:6:18: error: unexpected character '\\x00'",
            '  expected a new item (`domain`, `scenario`, `use`, `type`, `predicate`, `action`, ...), the end of the file or `and`',
            '  hint: this does not look like a cpsdsl text file',
        ],
        id='nul',
    ),
    pytest.param(
        {'s.cps': W + 'location loc_b = (0.1 0.2)\ngoal cooking(cup)\n'},
        [
            's.cps:6:23: error: unexpected `0.2`',
            '  expected `)` or `,`',
        ],
        id='missing_comma',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller shake(target = o) { rate = 7 cm/s in [1, 150 }\n'},
        [
            'm.cpsd:3:75: error: unexpected `}`',
            '  expected `]`',
        ],
        id='missing_bracket',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o item) := visible(o)\n'},
        [
            'm.cpsd:3:15: error: unexpected `item`',
            '  expected `:`',
        ],
        id='colon_param',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : contaner box(0.1, 0.1, 0.1) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:15: error: unknown type `contaner`',
            '  hint: did you mean `container`?',
        ],
        id='unknown_type',
    ),
    pytest.param(
        {'s.cps': W + 'entity cup : container box(0.1, 0.1, 0.1) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:8: error: duplicate entity `cup`',
            '  hint: first declared at s.cps:4:8',
        ],
        id='dup_entity',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, 0.1, 0.1) at loc_b\ngoal cooking(cup)\n'},
        [
            's.cps:6:47: error: unknown location `loc_b`',
            '  hint: did you mean `loc_a`?',
        ],
        id='unknown_location',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, 0.1, 0.1) color bleu at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:50: error: unknown colour `bleu`',
            '  expected `black`, `blue`, `brown`, `green`, `grey`, `orange`, `purple`, `red`, `white`, `yellow`',
            '  hint: did you mean `blue`?',
        ],
        id='unknown_colour',
    ),
    pytest.param(
        {'s.cps': W + 'goal cookin(cup)\n'},
        [
            's.cps:6:6: error: unknown predicate `cookin` in the goal',
            '  hint: did you mean `cooking`?',
        ],
        id='unknown_goal_pred',
    ),
    pytest.param(
        {'s.cps': W + 'goal visible(cup)\n'},
        [
            's.cps:6:6: error: unknown predicate `visible` in the goal',
            '  hint: did you mean `is_visible`?',
        ],
        id='relation_in_goal',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cupp)\n'},
        [
            's.cps:6:14: error: unknown object `cupp`',
            '  hint: did you mean `cup`?',
        ],
        id='unknown_goal_obj',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := visibel(o)\n'},
        [
            'm.cpsd:3:25: error: unknown relation or predicate `visibel`',
            '  hint: did you mean `visible`?',
        ],
        id='unknown_relation',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller shak(target = o)\n'},
        [
            'm.cpsd:3:30: error: unknown skill `shak`',
            '  expected `motion`, `motion_with`, `pick_place`, `press`, `pull`, `push`, `shake`, `turn`, `uncover`, `wait`',
            '  hint: did you mean `shake`?',
        ],
        id='unknown_skill',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller pick_place(object = o, on = o)\n'},
        [
            'm.cpsd:3:53: error: skill `pick_place` has no role `on`',
            '  expected `object` or `onto`',
            '  hint: did you mean `onto`?',
        ],
        id='unknown_role',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a() controller wait\naction a() controller wait\n'},
        [
            'm.cpsd:4:8: error: duplicate action `a`',
            '  hint: first declared at m.cpsd:3:8',
        ],
        id='dup_action',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p() := true\npredicate p() := false\n'},
        [
            'm.cpsd:4:11: error: duplicate predicate `p`',
            '  hint: first declared at m.cpsd:3:11',
        ],
        id='dup_predicate',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate at(o: item, l: location) := near(o, l, 0.05)\naction a(o: item, from: location) controller wait pre at(o, from) eff not at(o, frm)\n'},
        [
            'm.cpsd:4:81: error: `frm` is not a parameter of this action',
            '  hint: did you mean `from`?',
        ],
        id='unknown_param',
    ),
    pytest.param(
        {'s.cps': W + 'goal at(cup)\n'},
        [
            's.cps:6:6: error: predicate `at` takes 2 arguments, not 1',
        ],
        id='pred_arity',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := near(o, 0.05)\n'},
        [
            'm.cpsd:3:25: error: relation `near` takes 3 arguments, not 2',
        ],
        id='rel_arity',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cover)\n'},
        [
            's.cps:6:14: error: type mismatch: `cover` is a `lid`, but `cooking` expects a `container` here',
        ],
        id='type_mismatch',
    ),
    pytest.param(
        {'s.cps': W + 'goal at(cup, cover)\n'},
        [
            's.cps:6:14: error: type mismatch: `cover` is a `lid`, but `at` expects a `location` here',
        ],
        id='type_mismatch_loc',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := lifted(o, o)\n'},
        [
            'm.cpsd:3:35: error: argument of `lifted` must be a number',
            '  expected a number',
        ],
        id='needs_number',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := touching(o, 1)\n'},
        [
            'm.cpsd:3:37: error: argument of `touching` must not be a number',
            '  expected an entity or `robot`',
        ],
        id='not_number',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := height(o)\n'},
        [
            'm.cpsd:3:25: error: `height` is a measure: compare it with a number',
            '  hint: for example `height(o) < 0`',
        ],
        id='measure_bare',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := visible(o) > 0\n'},
        [
            'm.cpsd:3:25: error: unknown measure `visible`',
            '  hint: `visible` is true or false, not a number; measures are joint, opening, distance, position_x, position_y, height, size_x, size_y, size_z',
        ],
        id='relation_compared',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := colored(o, gren) or shaped(o, 3) or typed(o, iten)\n'},
        [
            "m.cpsd:3:36: error: argument of `colored` must be a colour's name",
            '  expected one of red, green, blue, white, black, grey, yellow, orange, brown, purple',
            '  hint: did you mean `green`?',
            "m.cpsd:3:55: error: argument of `shaped` must be a shape's kind",
            '  expected one of box, cylinder, plate, button, drawer, door, lever, knob, asset',
            "m.cpsd:3:70: error: argument of `typed` must be a declared type's name",
            '  expected one of item',
            '  hint: did you mean `item`?',
        ],
        id='colour_and_shape_words',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item, l: location) := visible(l)\n'},
        [
            'm.cpsd:3:46: error: `l` is a location; `visible` expects an entity here',
            '  expected an entity',
        ],
        id='location_for_entity',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { rate = 200 cm/s in [1, 150] }\n'},
        [
            'm.cpsd:3:56: error: default 200 of `rate` is outside its range [1, 150]',
        ],
        id='default_out',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { orientation = 90 deg in [90, 90] }\n'},
        [
            'm.cpsd:3:74: error: empty range [90, 90] for `orientation`',
            '  hint: a parameter that cannot vary needs no range; give lower < upper',
        ],
        id='empty_range',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { movement_magnitude = 0.1 m in [0.3, 0.01] }\n'},
        [
            'm.cpsd:3:80: error: inverted range [0.3, 0.01] for `movement_magnitude`',
            '  hint: write [0.01, 0.3]',
        ],
        id='inverted_range',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { rate = 7 cm/h in [1, 150] }\n'},
        [
            'm.cpsd:3:58: error: unknown unit `cm/h`',
            '  expected Hz, N, N/m, Nm, Nm/rad, Nms/rad, Ns/m, cm, cm/s, deg, deg/s, kg, m, m/s, mm, mm/s, rad, rad/s, s',
            '  hint: did you mean `cm/s`?',
        ],
        id='unknown_unit',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { orientation = 7 dg in [1, 150] }\n'},
        [
            'm.cpsd:3:65: error: unknown unit `dg`',
            '  expected Hz, N, N/m, Nm, Nm/rad, Nms/rad, Ns/m, cm, cm/s, deg, deg/s, kg, m, m/s, mm, mm/s, rad, rad/s, s',
            '  hint: did you mean `deg`?',
        ],
        id='unknown_unit_hint',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { orientation = 90 cm in [0, 180] }\n'},
        [
            'm.cpsd:3:66: error: `cm` measures length, but `orientation` is an angle',
            '  expected deg, rad',
        ],
        id='dim_mismatch',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller shake(target = o) { rate = 7 Hz in [1, 150] }\n'},
        [
            'm.cpsd:3:59: error: `Hz` measures frequency, but `rate` is a speed',
            '  expected m/s, cm/s, mm/s',
        ],
        id='dim_mismatch2',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { orientation = side of {side, top} }\n'},
        [
            'm.cpsd:3:63: error: `orientation` of skill `push` is an angle, not a choice of words',
            '  expected a number, a unit and a range: `orientation = NUMBER deg in [LOWER, UPPER]`',
        ],
        id='discrete_numeric',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push(target = o) { speed = 7 cm/s in [1, 150] }\n'},
        [
            'm.cpsd:3:49: error: skill `push` has no parameter `speed`',
            '  expected `rate`, `orientation`, `movement_magnitude`',
        ],
        id='unknown_skill_param',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item) controller push\n'},
        [
            'm.cpsd:3:30: error: skill `push` needs its role `target` bound to a parameter',
            '  hint: write `controller push(target = PARAM)`',
        ],
        id='missing_role',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container cylinder(0.1) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:25: error: shape `cylinder` takes 2 sizes (r, h), not 1',
        ],
        id='shape_arity',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, -0.1, 0.1) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:34: error: sizes must be positive (m)',
        ],
        id='negative_size',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container sphere(0.1) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:25: error: unknown shape `sphere`',
            '  expected `asset`, `box`, `button`, `cylinder`, `door`, `drawer`, `knob`, `lever`, `plate`',
        ],
        id='unknown_shape',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  covr.mass = 6\n}\n'},
        [
            's.cps:8:3: error: novelty changes `covr`, which is not an entity of the scenario',
            '  expected an entity, `table` or `robot`',
            '  hint: did you mean `cover`?',
        ],
        id='nov_entity',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  remove lid\n}\n'},
        [
            's.cps:8:10: error: novelty removes `lid`, which is not an entity of the scenario',
        ],
        id='nov_remove',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  redefine powerd(h: heater) := true\n}\n'},
        [
            's.cps:8:12: error: novelty redefines `powerd`, which is not a predicate',
            '  hint: did you mean `powered`?',
        ],
        id='nov_redefine',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  redefine powered(h: item) := true\n}\n'},
        [
            's.cps:8:23: error: `powered` is declared with a `heater` here, not an `item`',
        ],
        id='nov_redefine_type',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  controller psh.rate = 3\n}\n'},
        [
            's.cps:8:14: error: unknown action `psh`',
            '  hint: did you mean `push`?',
        ],
        id='nov_action',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  controller push.rat *= 0.5\n}\n'},
        [
            's.cps:8:19: error: action `push` has no controller parameter `rat`',
            '  expected `rate`, `orientation`, `movement_magnitude`',
            '  hint: did you mean `rate`?',
        ],
        id='nov_ctrl_param',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  controller cook.rate = 1\n}\n'},
        [
            's.cps:8:19: error: action `cook` has no controller parameter `rate`',
            '  hint: its controller (`wait`) has no parameters to change',
        ],
        id='nov_ctrl_noparams',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  cover.weight = 6\n}\n'},
        [
            's.cps:8:9: error: `weight` is not a property of `cover` a novelty can change',
            '  expected `mass`, `friction`, `restitution`, `yaw`, `sx`, `sy`, `sz`, `size`, `at`, `on`, `static`, `color`',
        ],
        id='nov_prop',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  cover.mass = 0\n}\n'},
        [
            's.cps:8:16: error: mass after the novelty must be positive (kg)',
            '  hint: a body that must not move is `static`',
        ],
        id='nov_mass0',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  cover.friction *= -2\n}\n'},
        [
            's.cps:8:21: error: a factor on friction must be positive',
        ],
        id='nov_friction_neg',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" {\n  add entity cover : lid box(0.1, 0.1, 0.1) on cup\n}\n'},
        [
            's.cps:8:14: error: novelty adds `cover`, but that name is taken',
        ],
        id='nov_add_taken',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\nnovelty n "d" { }\nnovelty n "e" { }\n'},
        [
            's.cps:8:9: error: duplicate novelty `n`',
            '  hint: first declared at s.cps:7:9',
        ],
        id='nov_dup',
    ),
    pytest.param(
        {'s.cps': 'scenario s\nuse a\ngoal p()\n', 'a.cpsd': 'domain a\nuse b\npredicate p() := true\n', 'b.cpsd': 'domain b\nuse a\n'},
        [
            'b.cpsd:2:5: error: import cycle: a -> b -> a',
            '  hint: remove one of these `use` lines',
        ],
        id='cycle',
    ),
    pytest.param(
        {'s.cps': 'scenario s\nuse kitchn\ngoal cooking(cup)\n'},
        [
            's.cps:2:5: error: no domain module `kitchn`',
            '  expected a file kitchn.cpsd',
            "  hint: modules are looked up next to the file, in a domains/ folder next to or above it, in --path folders, in CPSDSL_PATH and in cpsdsl's library (`kitchen`, `workshop`); did you mean `kitchen`?",
        ],
        id='missing_module',
    ),
    pytest.param(
        {'s.cps': 'scenario s\nuse t\n', 't.cpsd': 'scenario t\n'},
        [
            's.cps:1:10: error: scenario `s` has no goal',
            '  expected a `goal` item, e.g. `goal cooking(cup)`',
            't.cpsd:1:10: error: `t` is a scenario, not a domain module',
            '  hint: only domain modules (`domain NAME`, .cpsd files) can be used',
        ],
        id='scenario_as_module',
    ),
    pytest.param(
        {'s.cps': 'scenario s\nuse a\n', 'a.cpsd': 'domain a\nuse a\n'},
        [
            'a.cpsd:2:5: error: import cycle: a -> a',
            '  hint: remove one of these `use` lines',
            's.cps:1:10: error: scenario `s` has no goal',
            '  expected a `goal` item, e.g. `goal cooking(cup)`',
        ],
        id='self_cycle',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\njitter cupp.x +- 0.01\n'},
        [
            's.cps:7:8: error: unknown entity `cupp`',
            '  hint: did you mean `cup`?',
        ],
        id='jitter_entity',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\njitter cup.z +- 0.01\n'},
        [
            's.cps:7:12: error: cannot jitter `z`',
            '  expected `x`, `y`, `mass`, `friction`',
        ],
        id='jitter_prop',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\njitter cup.mass +- 0 %\n'},
        [
            's.cps:7:20: error: a jitter amount must be positive',
        ],
        id='jitter_zero',
    ),
    pytest.param(
        {'s.cps': W + 'region ws = (0.5, 0.5) .. (0.5, 0.9)\ngoal cooking(cup)\n'},
        [
            's.cps:6:8: error: region `ws` is empty or inverted',
            '  hint: write (x0, y0) .. (x1, y1) with x0 < x1, y0 < y1',
        ],
        id='region_empty',
    ),
    pytest.param(
        {'s.cps': W + 'region ice = (0.5, -0.1) .. (0.6, 0.1) friction 150\ngoal cooking(cup)\n'},
        [
            's.cps:6:49: error: friction of 150 of region `ice` is not physical',
            '  expected a value in [0, 100]',
        ],
        id='region_friction',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype a : b\ntype b : a\n'},
        [
            'm.cpsd:2:6: error: type `a` is its own ancestor',
            '  hint: types form a tree: a : b : a',
        ],
        id='type_cycle',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := q(o)\npredicate q(o: item) := p(o)\n'},
        [
            'm.cpsd:3:11: error: the grounding of `p` depends on itself',
            '  hint: a grounding may use other predicates, but not recursively',
            'm.cpsd:4:11: error: the grounding of `q` depends on itself',
            '  hint: a grounding may use other predicates, but not recursively',
        ],
        id='pred_recursion',
    ),
    pytest.param(
        {'s.cps': W + ''},
        [
            's.cps:1:10: error: scenario `s` has no goal',
            '  expected a `goal` item, e.g. `goal cooking(cup)`',
        ],
        id='no_goal',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\ngoal covered(cup)\n'},
        [
            's.cps:7:6: error: a scenario has one goal',
            '  hint: join the goals with `and`',
        ],
        id='two_goals',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, 0.1, 0.1) mass 2\ngoal cooking(cup)\n'},
        [
            's.cps:6:8: error: entity `bowl` has no place',
            '  expected `at LOCATION`, `at (x, y)` or `on ENTITY`',
        ],
        id='no_place',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, 0.1, 0.1) at loc_a on cup\ngoal cooking(cup)\n'},
        [
            's.cps:6:53: error: entity `bowl` is placed twice',
        ],
        id='placed_twice',
    ),
    pytest.param(
        {'s.cps': 'scenario s\nuse kitchen\nlocation loc_a = (0.5, 0.0)\nentity cup : container cylinder(r=0.035, h=0.08) mass 1.0 on cover\nentity cover : lid box(0.09, 0.09, 0.02) on cup\ngoal cooking(cup)\n'},
        [
            's.cps:4:8: error: entity `cup` stands on itself through cup on cover on cup',
            's.cps:5:8: error: entity `cover` stands on itself through cover on cup on cover',
        ],
        id='stack_cycle',
    ),
    pytest.param(
        {'s.cps': W + 'robot pand at (0, 0)\ngoal cooking(cup)\n'},
        [
            's.cps:6:7: error: unknown robot `pand`',
            '  expected `panda`',
            '  hint: did you mean `panda`?',
        ],
        id='unknown_robot',
    ),
    pytest.param(
        {'s.cps': W + 'location loc_b = (0.1, 0.2, 0.3)\ngoal cooking(cup)\n'},
        [
            's.cps:6:19: error: a position has 2 coordinates (x, y), not 3',
        ],
        id='coord3',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, 0.1, 0.1) mass 0 at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:49: error: mass must be positive (kg)',
            '  hint: a body that must not move is `static`',
        ],
        id='mass_zero',
    ),
    pytest.param(
        {'s.cps': W + 'entity bowl : container box(0.1, 0.1, 0.1) color (1, 0.5) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:6:44: error: a colour is (r, g, b) or (r, g, b, a) with values in [0, 1]',
        ],
        id='bad_rgb',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\nlocation l = (0, 0)\n'},
        [
            'm.cpsd:3:10: error: only a scenario can describe a world',
            '  hint: move this into the scenario (.cps) that uses this module',
        ],
        id='world_in_domain',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype location\n'},
        [
            'm.cpsd:2:6: error: `location` is a built-in type and cannot be declared',
        ],
        id='builtin_type',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\npredicate p(o: item) := exists o: item . visible(o)\n'},
        [
            'm.cpsd:3:32: error: `o` is already bound here',
            '  hint: pick another variable name',
        ],
        id='already_bound',
    ),
    pytest.param(
        {'m.cpsd': 'type item\n'},
        [
            'm.cpsd:1:6: error: the file does not say what it is',
            '  expected `scenario NAME` or `domain NAME` as its first item',
        ],
        id='no_header',
    ),
    pytest.param(
        {'s.cps': 'domain s\n'},
        [
            's.cps:1:8: error: a .cps file holds a scenario',
            '  expected `scenario NAME`',
            '  hint: domain modules are .cpsd files',
        ],
        id='cps_domain',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(l: location) controller push(target = l)\n'},
        [
            'm.cpsd:3:48: error: role `target` needs an entity, and `l` is a location',
        ],
        id='role_location',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\njitter cover.x +- 0.01\n'},
        [
            's.cps:7:14: error: cannot jitter `cover.x`: it stands on `cup`',
            '  hint: jitter its support instead (`cup.x`)',
        ],
        id='jitter_on',
    ),
    pytest.param(
        {'s.cps': W + 'goal cooking(cup)\njitter cup.mass +- 100 %\n'},
        [
            's.cps:7:20: error: a jitter of mass is relative and must stay below 100%',
            '  hint: `+- 100 %` could make it zero or negative',
        ],
        id='jitter_relative',
    ),
    pytest.param(
        {'s.cps': W + 'region loc_a = (0, 0) .. (1, 1)\ngoal cooking(cup)\n'},
        [
            's.cps:6:8: error: `loc_a` is already a location',
        ],
        id='region_name_taken',
    ),
    pytest.param(
        {'s.cps': 'scenario s\nuse kitchen\nlocation loc_a = (0.5, 0.0)\nregion ws = (0, 0) .. (1, 1)\nentity cup : container cylinder(r=0.035, h=0.08) mass 1.0 at loc_a\nentity cover : lid box(0.09, 0.09, 0.02) on cup\nentity ws : item box(0.1, 0.1, 0.1) at loc_a\ngoal cooking(cup)\n'},
        [
            's.cps:7:8: error: `ws` is already a region',
        ],
        id='entity_is_region',
    ),
    pytest.param(
        {'m.cpsd': 'domain m\ntype item\naction a(o: item, p: item) controller push(target = o, target = p)\n'},
        [
            'm.cpsd:3:56: error: role `target` is bound twice',
        ],
        id='role_twice',
    ),
    pytest.param(
        {'s.cps': W + 'location far = (1e400, 0)\ngoal cooking(cup)\n'},
        [
            's.cps:6:17: error: number `1e400` is too large',
            '  hint: numbers must be finite (at most about 1.8e308)',
        ],
        id='number_too_large',
    ),
    pytest.param(
        {'s.cps': W + 'table size (0.5, 0.5, 0.1)\ngoal cooking(cup)\n'},
        [
            "s.cps:6:13: error: the table's size has 2 values (sx, sy), not 3",
        ],
        id='table_size_coords',
    ),
]


def test_enough_cases():
    assert len(CASES) >= 30
    assert len({p.id for p in CASES}) == len(CASES)


@pytest.mark.parametrize("files, expected", CASES)
def test_exact_diagnostic(folder, files, expected):
    assert shown(diagnose(files)) == expected


# ---- several errors in one pass -------------------------------------------------------------


def test_many_errors_in_one_scenario(folder):
    text = (
        "scenario s\n"
        "use kitchen\n"
        "location loc_a = (0.5, 0.0)\n"
        "entity cup : contaner cylinder(r=0.035, h=0.08) at loc_a\n"  # unknown type
        "entity cover : lid box(0.09, 0.09, 0.02) on cupp color bleu\n"  # unknown entity, colour
        "entity cover : lid box(0.09, 0.09) at loc_a\n"  # duplicate, shape arity
        "location loc_b = (0.1 0.2)\n"  # syntax error
        "goal cookin(cup) and not at(cover)\n"  # unknown predicate, arity
        'novelty n "d" {\n'
        "  cover.mas = 2\n"  # not a property
        "  remove lidd\n"  # no such entity
        "  controller push.rate = 3\n"  # fine
        "}\n"
        "jitter cup.z +- 0.1\n"  # cannot jitter z
    )
    err = diagnose({"s.cps": text})
    firsts = [line for line in shown(err) if not line.startswith("  ")]
    assert firsts == [
        "s.cps:4:14: error: unknown type `contaner`",
        "s.cps:5:45: error: unknown entity `cupp`",
        "s.cps:5:56: error: unknown colour `bleu`",
        "s.cps:6:8: error: duplicate entity `cover`",
        "s.cps:7:23: error: unexpected `0.2`",
        "s.cps:8:6: error: unknown predicate `cookin` in the goal",
        "s.cps:8:26: error: predicate `at` takes 2 arguments, not 1",
        "s.cps:10:9: error: `mas` is not a property of `cover` a novelty can change",
        "s.cps:11:10: error: novelty removes `lidd`, which is not an entity of the scenario",
        "s.cps:14:12: error: cannot jitter `z`",
    ]
    assert err.render().endswith("\n10 errors")


def test_errors_in_a_module_and_the_scenario_together(folder):
    err = diagnose({
        "s.cps": "scenario s\nuse m\nlocation l = (0, 0)\nentity e : thing box(0.1, 0.1, 0.1) at l\ngoal ready(e)\n",
        "m.cpsd": "domain m\ntype thing\npredicate ready(o: thing) := visibl(o)\npredicate ready(o: thing) := true\n"
                  "action a(o: thing) controller push(target = o) { rate = 9 cm/s in [10, 1] }\n",
    })
    firsts = [line for line in shown(err) if not line.startswith("  ")]
    assert firsts == [
        "m.cpsd:3:30: error: unknown relation or predicate `visibl`",
        "m.cpsd:4:11: error: duplicate predicate `ready`",
        "m.cpsd:5:68: error: inverted range [10, 1] for `rate`",
    ]


def test_syntax_errors_in_several_items(folder):
    err = diagnose({"s.cps": W + "location l1 = (1, \nlocation l2 = 3\ngoal cooking(cup) and\n"})
    assert shown(err) == [
        "s.cps:6:18: error: this item is incomplete",
        "  expected a number",
        "  hint: line 7 starts a new item (`location`)",
        "s.cps:7:15: error: unexpected `3`",
        "  expected `(`",
        "s.cps:8:22: error: unexpected end of file",
        "  expected a name or `not`",
        "  hint: the last item is incomplete",
    ]


# ---- rendering ------------------------------------------------------------------------------


def test_rendering_with_source_and_caret(folder):
    err = diagnose({"s.cps": W + "goal cooking(cupp)\n"})
    assert err.render() == (
        "s.cps:6:14: error: unknown object `cupp`\n"
        "    goal cooking(cupp)\n"
        "                 ^\n"
        "  hint: did you mean `cup`?\n"
        "1 error"
    )


def test_rendering_cuts_a_very_long_line_around_the_caret(folder):
    err = diagnose({"s.cps": W + "goal cooking(cup) and " + "covered(cup) and " * 1000 + "cookin(cup)\n"})
    (d,) = err.diagnostics
    text = d.render(err.sources["s.cps"]).splitlines()
    assert text[0] == f"s.cps:6:{22 + 17 * 1000 + 1}: error: unknown predicate `cookin` in the goal"
    assert len(text[1]) < 220 and text[1].lstrip().startswith("...")
    assert text[1][text[2].index("^"):].startswith("cookin(cup)")


def test_tabs_do_not_shift_the_caret(folder):
    err = diagnose({"s.cps": W + "goal\tcooking(cupp)\n"})
    text = err.render().splitlines()
    assert text[2].index("^") == text[1].index("cupp")


# ---- exit codes through the CLI ---------------------------------------------------------------


def cli(*args, cwd=None, timeout=TIMEOUT_S) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("CPSDSL_DEBUG", "CPSDSL_PATH")}
    return subprocess.run([sys.executable, "-m", "cpsdsl", *args], capture_output=True, cwd=cwd,
                          timeout=timeout, env=env)


@pytest.mark.integration
def test_exit_0_on_a_clean_file():
    r = cli("check", str(ROOT / "scenarios" / "burner.cps"))
    assert r.returncode == 0, r.stderr
    assert r.stdout.decode().endswith("ok (7 actions, 11 predicates, 5 entities, 1 novelty)\n")
    assert r.stderr == b""


@pytest.mark.integration
def test_exit_1_on_errors(folder):
    Path("s.cps").write_text(W + "goal cookin(cup)\n")
    r = cli("check", "s.cps", cwd=folder)
    assert r.returncode == 1
    assert r.stdout == b""
    assert r.stderr.decode().splitlines()[0] == "s.cps:6:6: error: unknown predicate `cookin` in the goal"
    assert r.stderr.decode().endswith("1 error\n")


@pytest.mark.integration
def test_exit_2_on_a_missing_file(folder):
    r = cli("check", "nope.cps", cwd=folder)
    assert (r.returncode, r.stderr.decode()) == (2, "cpsdsl: error: nope.cps: no such file\n")


@pytest.mark.integration
def test_exit_2_on_a_directory(folder):
    r = cli("check", "domains", cwd=folder)
    assert (r.returncode, r.stderr.decode()) == (2, "cpsdsl: error: domains: is a directory, expected a .cps or .cpsd file\n")


@pytest.mark.integration
def test_exit_2_on_non_utf8(folder):
    Path("latin.cps").write_bytes("scenario s\n# caf\u00e9\n".encode("latin-1"))
    r = cli("check", "latin.cps", cwd=folder)
    assert (r.returncode, r.stderr.decode()) == (2, "cpsdsl: error: latin.cps: not a UTF-8 text file (byte 16)\n")


@pytest.mark.integration
def test_exit_2_on_usage_errors(folder):
    assert cli("check", cwd=folder).returncode == 2
    assert cli("frobnicate", cwd=folder).returncode == 2
    r = cli("compile", str(ROOT / "scenarios" / "burner.cps"), "--novelty", "nope", cwd=folder)
    assert r.returncode == 2
    assert r.stderr.decode().endswith("no novelty `nope` (it has: needs_button)\n")


@pytest.mark.integration
def test_exit_1_from_compile_on_errors(folder):
    Path("s.cps").write_text(W + "goal cookin(cup)\n")
    r = cli("compile", "s.cps", "--out", "out", cwd=folder)
    assert r.returncode == 1 and not (folder / "out").exists()


# ---- pathological inputs: never a traceback, never a hang ---------------------------------------------


def no_crash(path: Path, cwd: Path) -> subprocess.CompletedProcess:
    r = cli("check", str(path), cwd=cwd, timeout=30)
    err = r.stderr.decode("utf-8", "replace")
    assert "Traceback" not in err and "internal error" not in err, err[-2000:]
    assert r.returncode in (1, 2), (r.returncode, err[-2000:])
    return r


@pytest.mark.integration
def test_binary_garbage(folder):
    rng = random.Random(7)
    Path("garbage.cps").write_bytes(bytes(rng.randrange(256) for _ in range(20000)))
    assert no_crash(Path("garbage.cps"), folder).returncode == 2


@pytest.mark.integration
def test_utf8_garbage(folder):
    rng = random.Random(11)
    text = "".join(chr(rng.choice([rng.randrange(32, 127), rng.randrange(0x80, 0x3000), 10, 0]))
                   for _ in range(20000))
    Path("garbage.cps").write_text(text, encoding="utf-8")
    assert no_crash(Path("garbage.cps"), folder).returncode == 1


@pytest.mark.integration
def test_a_20000_character_name(folder):
    name = "a" * 20000
    Path("long.cps").write_text(f"scenario s\nuse kitchen\nlocation {name} = (0, 0)\ngoal cooking({name})\n")
    r = no_crash(Path("long.cps"), folder)
    lines = r.stderr.decode().splitlines()
    assert lines[0] == "long.cps:3:10: error: name is 20000 characters long"
    assert "  hint: names may have at most 128 characters" in lines
    assert max(len(line) for line in lines) < 300


@pytest.mark.integration
def test_5000_nested_parentheses(folder):
    Path("deep.cps").write_text("scenario s\nuse kitchen\npredicate p(o: item) := " + "(" * 5000
                                + "visible(o)" + ")" * 5000 + "\ngoal cooking(cup)\n")
    r = no_crash(Path("deep.cps"), folder)
    assert r.stderr.decode().splitlines()[0] == "deep.cps:3:89: error: this item is nested too deeply"


@pytest.mark.integration
def test_5000_stacked_nots(folder):
    Path("nots.cps").write_text("scenario s\nuse kitchen\npredicate p(o: item) := " + "not " * 5000
                                + "visible(o)\ngoal cooking(cup)\n")
    r = no_crash(Path("nots.cps"), folder)
    assert r.stderr.decode().splitlines()[0] == f"nots.cps:3:{25 + 4 * 64}: error: this item is nested too deeply"


@pytest.mark.integration
def test_5000_nested_quantifiers_and_latches(folder):
    body = "".join(f"exists v{i}: item . latched " for i in range(2500)) + "visible(o)"
    Path("q.cps").write_text(f"scenario s\nuse kitchen\npredicate p(o: item) := {body}\ngoal cooking(cup)\n")
    no_crash(Path("q.cps"), folder)


@pytest.mark.integration
def test_a_very_long_flat_conjunction_is_fine(folder):
    Path("flat.cps").write_text(W + "goal " + " and ".join(["covered(cup)"] * 5000) + "\n")
    r = cli("check", "flat.cps", cwd=folder, timeout=30)
    assert r.returncode == 0, r.stderr.decode()[-500:]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_truncated_scenarios(folder, path, monkeypatch):
    """`cpsdsl check` through `cli.main` in-process (the command's exit codes in a process: the
    tests above); a crash here is the exception itself."""
    monkeypatch.delenv("CPSDSL_DEBUG", raising=False)  # the output a user sees
    text = path.read_text(encoding="utf-8")
    # cut before the goal (no goal, or a broken item) or inside the novelty's braces (no `}`):
    # never a valid file, so always exit 1
    start, goal, brace, end = text.index("scenario "), text.index("\ngoal "), text.index("{"), text.rindex("}")
    for cut in (start + (goal - start) // 2, goal + 8, (brace + end) // 2):
        Path(f"cut{cut}.cps").write_text(text[:cut], encoding="utf-8")
        r = main_in_process(["check", f"cut{cut}.cps"], cwd=folder, timeout_s=30)
        assert "Traceback" not in r.stderr and "internal error" not in r.stderr, r.stderr[-2000:]
        assert r.returncode == 1, (r.returncode, r.stderr[-2000:])


@pytest.mark.parametrize("path", SHIPPED + [ROOT / "domains" / "kitchen.cpsd"], ids=lambda p: p.name)
def test_truncated_at_every_point(folder, path):
    """In-process, every 19th character: a Model or located diagnostics, nothing else."""
    text = path.read_text(encoding="utf-8")
    outcomes = set()
    for cut in range(0, len(text), 19):
        Path("t" + path.suffix).write_text(text[:cut], encoding="utf-8")
        try:
            load("t" + path.suffix)
            outcomes.add("clean")
        except LangError as e:
            outcomes.add("errors")
            for d in e.diagnostics:
                lines = e.sources[d.file].split("\n")
                assert 1 <= d.line <= len(lines) and 1 <= d.col <= len(lines[d.line - 1]) + 1, (cut, d)
    assert "errors" in outcomes


def test_an_empty_file_is_an_error(folder):
    err = diagnose({"s.cps": "# only a comment\n\n"})
    assert shown(err) == ["s.cps:1:1: error: the file is empty",
                          "  expected `scenario NAME` or `domain NAME` as its first item"]
