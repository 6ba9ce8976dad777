"""Semantic diff of two PDDL domains or problems, and the canonical printer command.

A text diff of PDDL drowns in noise: the order of actions, declarations and
conjuncts, parameter names, requirement spellings.  Here both files are read
into the IR and compared by meaning: collections as sets, formulas as sets of
top-level conjuncts in canonical order, quantified variables up to renaming,
action parameters by position (a plan names arguments by position, so their
order matters but their names do not).  Everything the report shows from the
second file is written in the first file's parameter names.

Learned variants (`push_rate_76_5`, provenance comment `; learned: parent=push
...`) are grouped under their parent and summarised against it: "same as
push", "push + (pressed ?o)".

Exit codes follow diff(1): 0 equal, 1 different, 2 trouble.
"""

from __future__ import annotations

import difflib
import itertools
import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

from rich.text import Text

from ..provenance import COMMENT_PREFIX, PREDICATE_PREFIX, format_value, named_after, parse_comment, typed
from . import ir
from .render import render_domain, render_problem
from .read import read_file
from .report import Entry, Report, Variant

# Requirements that stand for several others (PDDL 1.2 and 3.1).
_REQUIREMENT_PARTS = {
    ":adl": (":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality", ":quantified-preconditions", ":conditional-effects"),
    ":quantified-preconditions": (":existential-preconditions", ":universal-preconditions"),
    ":fluents": (":numeric-fluents", ":object-fluents"),
}

TOTAL_COST = ir.Atom("total-cost")
MAX_GROUNDINGS = 4096  # bindings tried for a variant that fixed arguments; beyond, it is compared by position


class Trouble(Exception):
    """Arguments that cannot be compared: exit code 2."""


# --------------------------------------------------------------------------
# Renaming


def rename(f, mapping: dict[str, str]):
    """`f` with free variables renamed by `mapping`, renaming bound ones that would be captured."""
    if f is None or isinstance(f, float):
        return f
    if isinstance(f, ir.Atom):
        return ir.Atom(f.predicate, tuple(mapping.get(a, a) for a in f.args))
    if isinstance(f, ir.Eq):
        return ir.Eq(mapping.get(f.left, f.left), mapping.get(f.right, f.right))
    if isinstance(f, ir.Increase):
        return ir.Increase(rename(f.fluent, mapping), rename(f.amount, mapping))
    if isinstance(f, (ir.Exists, ir.Forall)):
        inner = {k: v for k, v in mapping.items() if k not in {p for p, _ in f.params}}
        taken = set(inner.values())
        params = []
        for v, t in f.params:
            if v in taken:
                inner[v] = _fresh(v, taken)
            taken.add(inner.get(v, v))
            params.append((inner.get(v, v), t))
        return type(f)(tuple(params), rename(f.body, inner))
    return ir.map_children(f, lambda c: rename(c, mapping))  # not, and, or, imply, when


def _fresh(var: str, taken: set[str]) -> str:
    n = 2
    while f"{var}{n}" in taken:
        n += 1
    return f"{var}{n}"


def _alpha(f, depth: int = 0):
    """`f` with quantified variables named by nesting depth and position, so equal-up-to-renaming is equal."""
    if isinstance(f, (ir.Exists, ir.Forall)):
        names = {v: f"?#{depth}.{i}" for i, (v, _) in enumerate(f.params)}
        body = _alpha(rename(f.body, names), depth + 1)
        return type(f)(tuple((names[v], t) for v, t in f.params), body)
    return ir.map_children(f, lambda c: _alpha(c, depth))


def _param_map(a_params, b_params) -> dict[str, str]:
    """Second file's parameters -> first file's names, by position; extra ones keep theirs unless taken."""
    mapping = {vb: va for (va, _), (vb, _) in zip(a_params, b_params)}
    taken = {va for va, _ in a_params}
    for vb, _ in b_params[len(a_params) :]:
        mapping[vb] = _fresh(vb, taken) if vb in taken else vb
        taken.add(mapping[vb])
    return mapping


def _renamed_params(params, mapping) -> tuple:
    return tuple((mapping.get(v, v), t) for v, t in params)


# --------------------------------------------------------------------------
# Comparison


def _literals(f) -> dict[str, str]:
    """Top-level conjuncts of a formula: canonical key (up to bound names) -> display text."""
    return {ir.sexpr(ir.canonical_formula(_alpha(c))): ir.sexpr(ir.canonical_formula(c)) for c in ir.conjuncts(ir.canonical_formula(f))}


def _set_changes(a: dict[str, str], b: dict[str, str], part: str | None = None) -> list[Entry]:
    """Added and removed entries between two key -> text maps, removed first, each sorted."""
    return [Entry("removed", a[k], part=part) for k in sorted(a.keys() - b.keys(), key=a.__getitem__)] + [
        Entry("added", b[k], part=part) for k in sorted(b.keys() - a.keys(), key=b.__getitem__)
    ]


def _map_changes(a: dict, b: dict, show) -> list[Entry]:
    """Changes between two name -> value maps; `show(name, value)` prints one side."""
    out = [Entry("removed", show(k, a[k])) for k in sorted(a.keys() - b.keys())]
    out += [Entry("added", show(k, b[k])) for k in sorted(b.keys() - a.keys())]
    out += [Entry("changed", show(k, a[k]), new=show(k, b[k])) for k in sorted(a.keys() & b.keys()) if a[k] != b[k]]
    return out


def _cost(eff) -> tuple[ir.Formula | None, str | None]:
    """An effect without its top-level `(increase (total-cost) x)` terms, and the cost they add."""
    terms = [c for c in ir.conjuncts(eff) if isinstance(c, ir.Increase) and c.fluent == TOTAL_COST]
    rest = ir.conjoin(c for c in ir.conjuncts(eff) if c not in terms)
    amounts = sorted(ir.sexpr(t.amount) if isinstance(t.amount, ir.Atom) else ir.number(t.amount) for t in terms)
    return rest, " + ".join(amounts) or None


def action_changes(a: ir.ActionIR, b: ir.ActionIR, costs: bool) -> list[Entry]:
    """Parameter, precondition, effect (and, if `costs`, cost) changes from `a` to `b`, in `a`'s parameter names.

    Without `costs` the `total-cost` terms are left out: when only one domain
    has action costs, every action would otherwise differ by its cost, and
    that difference is already reported once, as the `total-cost` function.
    """
    mapping = _param_map(a.params, b.params)
    b_params = _renamed_params(b.params, mapping)
    out = []
    for i in range(max(len(a.params), len(b_params))):
        pa = a.params[i] if i < len(a.params) else None
        pb = b_params[i] if i < len(b_params) else None
        if pa is None:
            out.append(Entry("added", ir.typed([pb]), part="parameters"))
        elif pb is None:
            out.append(Entry("removed", ir.typed([pa]), part="parameters"))
        elif pa[1] != pb[1]:
            out.append(Entry("changed", ir.typed([pa]), new=ir.typed([pb]), part="parameters"))
    out += _set_changes(_literals(a.pre), _literals(rename(b.pre, mapping)), "precondition")
    (eff_a, cost_a), (eff_b, cost_b) = _cost(a.eff), _cost(rename(b.eff, mapping))
    out += _set_changes(_literals(eff_a), _literals(eff_b), "effect")
    if costs and cost_a != cost_b:
        out.append(Entry("changed", cost_a or "none", new=cost_b or "none", part="cost"))
    return out


def _signature(name: str, params) -> str:
    return f"({name}{' ' if params else ''}{ir.typed(params)})"


def _head(x: ir.ActionIR) -> str:
    return f"{x.name} ({ir.typed(x.params)})"


def _declarations(a, b) -> list[Entry]:
    """Predicate or function declarations, compared by name and parameter types."""

    def types(decls):
        return {n: tuple(t for _, t in ps) for n, ps in decls}

    pa, pb = dict(a), dict(b)
    ta, tb = types(a), types(b)
    out = [Entry("removed", _signature(n, pa[n])) for n in sorted(ta.keys() - tb.keys())]
    out += [Entry("added", _signature(n, pb[n])) for n in sorted(tb.keys() - ta.keys())]
    for n in sorted(ta.keys() & tb.keys()):
        if ta[n] != tb[n]:
            out.append(Entry("changed", _signature(n, pa[n]), new=_signature(n, _renamed_params(pb[n], _param_map(pa[n], pb[n])))))
    return out


def _requirements(reqs) -> set[str]:
    """Requirements with the composite ones (`:adl`, ...) spelled out; `:strips` is the default."""
    out, todo = {":strips"}, list(reqs)
    while todo:
        r = todo.pop()
        if r in _REQUIREMENT_PARTS:
            todo.extend(_REQUIREMENT_PARTS[r])
        else:
            out.add(r)
    return out


def provenance(action: ir.ActionIR) -> dict[str, str]:
    """The `key=value` pairs of a `learned: ...` comment line, or {}."""
    return next((parse_comment(line) for line in action.comment if line.strip().startswith(COMMENT_PREFIX)), {})


def parent_of(action: ir.ActionIR, names) -> str | None:
    """The action a learned variant was made from: from its provenance comment, else by its name.

    The name rule is `provenance.named_after` (`push_rate_76_5`,
    `push_rate_1_r_btn`; not `pick_up` for `pick`).  The longest matching parent wins;
    only the name's own prefixes are looked up in `names` (a set), so a
    domain of n actions costs n lookups, not n^2 matches.
    """
    parent = provenance(action).get("parent")
    if parent:
        return parent.lower()
    name = action.name
    prefixes = (name[:i] for i in range(len(name) - 1, 0, -1) if name[i] == "_")  # longest first
    return next((p for p in prefixes if p in names and named_after(name, p)), None)


def grounding(parent: ir.ActionIR, v: ir.ActionIR) -> dict[str, str]:
    """How a variant with fewer parameters instantiates its parent: parent parameter -> variant term.

    A learned variant may fix arguments of its parent (`push_orientation_120_r_btn`
    is push of r_btn from loc_e, with no parameters left).  The candidates for
    a parameter are the terms found at its argument positions in same-named
    atoms of the variant; the binding chosen is the one under which most of
    the parent's literals reappear in the variant.
    """
    where: dict[tuple[str, int], set[str]] = {}
    for a in itertools.chain(ir.atoms(v.pre), ir.atoms(v.eff)):
        for i, t in enumerate(a.args):
            where.setdefault((a.predicate, i), set()).add(t)
    candidates: dict[str, set[str]] = {p: set() for p, _ in parent.params}
    for a in itertools.chain(ir.atoms(parent.pre), ir.atoms(parent.eff)):
        for i, t in enumerate(a.args):
            if t in candidates:
                candidates[t] |= where.get((a.predicate, i), set())
    names = [p for p, c in candidates.items() if c]
    target = _literals(v.pre).keys() | _literals(v.eff).keys()
    variables = {x for x, _ in v.params}

    def score(choice):
        m = dict(zip(names, choice))
        return len((_literals(rename(parent.pre, m)).keys() | _literals(rename(parent.eff, m)).keys()) & target)

    def one_to_one(choice):  # two parameters may take the same constant, not the same variable
        used = [t for t in choice if t in variables]
        return len(used) == len(set(used))

    if math.prod(len(candidates[p]) for p in names) > MAX_GROUNDINGS:
        return {}
    choices = filter(one_to_one, itertools.product(*(sorted(candidates[p]) for p in names)))
    return dict(zip(names, max(choices, key=score, default=())))


def _ground(parent: ir.ActionIR, v: ir.ActionIR) -> tuple[ir.ActionIR, ir.ActionIR, str]:
    """Parent and variant made comparable by position when the variant fixed some arguments.

    Returns the parent with the fixed parameters replaced by their values, the
    variant with its parameters named as the parent's, and `?o=r_btn ...`."""
    binding = grounding(parent, v)
    variables = {x for x, _ in v.params}
    fixed = {p: t for p, t in binding.items() if t not in variables}
    back = {t: p for p, t in binding.items() if t in variables}
    order = [back.get(x, x) for x, _ in v.params]
    kept = sorted((pt for pt in parent.params if pt[0] not in fixed), key=lambda pt: order.index(pt[0]) if pt[0] in order else len(order))
    grounded = replace(parent, params=tuple(kept), pre=rename(parent.pre, fixed), eff=rename(parent.eff, fixed))
    renamed = replace(v, params=_renamed_params(v.params, back), pre=rename(v.pre, back), eff=rename(v.eff, back))
    return grounded, renamed, " ".join(f"{p}={t}" for p, t in fixed.items())


def _summary(v: ir.ActionIR, parent: ir.ActionIR | None, parent_name: str, costs: bool) -> str:
    """`same as push`, `push + (pressed ?o)`, `push - (at ?o ?from); cost 10 -> 1`, `push with ?o=r_btn ...`."""
    if parent is None:
        return f"variant of {parent_name}, which neither domain defines"
    label = parent_name
    if len(v.params) < len(parent.params):
        parent, v, fixed = _ground(parent, v)
        label = f"{parent_name} with {fixed}" if fixed else parent_name
    changes = action_changes(parent, v, costs)
    effect = [f"{SIGN[c.kind]} {c.text}" for c in changes if c.part == "effect"]
    other = [f"{c.part} {c.text} -> {c.new}" if c.new else f"{c.part} {SIGN[c.kind]} {c.text}" for c in changes if c.part != "effect"]
    same = not effect and all(c.part == "cost" for c in changes)
    return "; ".join([f"same as {label}" if same else " ".join([label] + effect)] + other)


def _has_costs(d: ir.DomainIR) -> bool:
    return any(name == TOTAL_COST.predicate for name, _ in d.functions)


def compare_domains(a: ir.DomainIR, b: ir.DomainIR, label_a: str, label_b: str) -> Report:
    costs = _has_costs(a) and _has_costs(b)
    names = {x.name for x in a.actions} | {x.name for x in b.actions}
    acts_a = {x.name: x for x in a.actions}
    acts_b = {x.name: x for x in b.actions}
    parents: dict[str, str | None] = {}
    for x in a.actions + b.actions:
        parents[x.name] = parents.get(x.name) or parent_of(x, names)
    ra = {n: x for n, x in acts_a.items() if parents[n] is None}
    rb = {n: x for n, x in acts_b.items() if parents[n] is None}
    actions = [Entry("removed", _head(ra[n])) for n in sorted(ra.keys() - rb.keys())]
    actions += [Entry("added", _head(rb[n])) for n in sorted(rb.keys() - ra.keys())]
    for n in sorted(ra.keys() & rb.keys()):
        changes = action_changes(ra[n], rb[n], costs)
        if changes:
            actions.append(Entry("changed", _head(ra[n]), details=tuple(changes)))

    variants = []
    learned = {n: p for n, p in parents.items() if p}  # each variant and the name of its parent
    for n, p in sorted(learned.items()):
        va, vb = acts_a.get(n), acts_b.get(n)
        details = tuple(action_changes(va, vb, costs)) if va and vb else ()
        if va and vb and not details:
            continue
        v = vb or acts_a[n]  # in one domain at least
        # summarised against the parent in the variant's own domain, else in the other one
        own, other = ((b, acts_b), (a, acts_a)) if vb else ((a, acts_a), (b, acts_b))
        home, parent = next(((d, acts[p]) for d, acts in (own, other) if p in acts), (own[0], None))
        with_costs = _has_costs(own[0]) and _has_costs(home)
        kind = "changed" if details else ("added" if vb else "removed")
        variants.append(Variant(n, p, kind, _summary(v, parent, p, with_costs), typed(provenance(v)), details))

    ea, eb = _requirements(a.requirements), _requirements(b.requirements)
    categories = {
        "name": [Entry("changed", a.name, new=b.name)] if a.name != b.name else [],
        "requirements": _set_changes({r: r for r in ea}, {r: r for r in eb}),
        "types": _map_changes(dict(a.types), dict(b.types), lambda t, p: f"{t} - {p}"),
        "constants": _map_changes(dict(a.constants), dict(b.constants), lambda c, t: f"{c} - {t}"),
        "predicates": _declarations(a.predicates, b.predicates),
        "functions": _declarations(a.functions, b.functions),
        "actions": actions,
        "lessons": _lessons(a, b),
    }
    texts = (render_domain(_uncommented(a)), render_domain(_uncommented(align(b, a))))
    return Report("domain", label_a, label_b, {k: tuple(v) for k, v in categories.items()}, tuple(variants), texts)


def _lessons(a: ir.DomainIR, b: ir.DomainIR) -> list[Entry]:
    """The learner's predicates (`learned_*`) and the preconditions over them that each action
    gained or lost: what a learned domain says beyond its costs, named once (cps/lessons.py)."""
    def learned(d):
        out = {f"predicate {_signature(n, ps)}": f"predicate {_signature(n, ps)}"
               for n, ps in d.predicates if n.startswith(PREDICATE_PREFIX)}
        for x in d.actions:
            for c in ir.conjuncts(ir.canonical_formula(x.pre)):
                if any(atom.predicate.startswith(PREDICATE_PREFIX) for atom in ir.atoms(c)):
                    out[f"{x.name} {ir.sexpr(ir.canonical_formula(_alpha(c)))}"] = f"{x.name} requires {ir.sexpr(c)}"
        return out
    return _set_changes(learned(a), learned(b))


def align(b: ir.DomainIR, a: ir.DomainIR) -> ir.DomainIR:
    """`b` with the parameters of actions, predicates and functions it shares with `a` renamed to `a`'s."""

    def decls(own, theirs):
        theirs = dict(theirs)
        return tuple((n, _renamed_params(ps, _param_map(theirs[n], ps)) if n in theirs else ps) for n, ps in own)

    refs = {y.name: y for y in a.actions}

    def action(x: ir.ActionIR) -> ir.ActionIR:
        if x.name not in refs:
            return x
        m = _param_map(refs[x.name].params, x.params)
        return replace(x, params=_renamed_params(x.params, m), pre=rename(x.pre, m), eff=rename(x.eff, m))

    return replace(b, predicates=decls(b.predicates, a.predicates), functions=decls(b.functions, a.functions), actions=tuple(map(action, b.actions)))


def _uncommented(x):
    if isinstance(x, ir.DomainIR):
        return replace(x, comment=(), actions=tuple(replace(y, comment=()) for y in x.actions))
    return replace(x, comment=())


def compare_problems(a: ir.ProblemIR, b: ir.ProblemIR, label_a: str, label_b: str) -> Report:
    def facts(p):
        return {ir.sexpr(f): ir.sexpr(f) for f in p.init if not isinstance(f, ir.InitNum)}

    def values(p):
        return {ir.sexpr(f.fluent): f.value for f in p.init if isinstance(f, ir.InitNum)}

    init = _set_changes(facts(a), facts(b))
    init += _map_changes(values(a), values(b), lambda f, v: f"(= {f} {ir.number(v)})")
    categories = {
        "name": [Entry("changed", a.name, new=b.name)] if a.name != b.name else [],
        "domain": [Entry("changed", a.domain, new=b.domain)] if a.domain != b.domain else [],
        "objects": _map_changes(dict(a.objects), dict(b.objects), lambda o, t: f"{o} - {t}"),
        "init": init,
        "goal": _set_changes(_literals(a.goal), _literals(b.goal)),
        "metric": [Entry("changed", a.metric or "none", new=b.metric or "none")] if a.metric != b.metric else [],
    }
    texts = (render_problem(_uncommented(a)), render_problem(_uncommented(b)))
    return Report("problem", label_a, label_b, {k: tuple(v) for k, v in categories.items()}, (), texts)


# --------------------------------------------------------------------------
# Files


def load(path: Path) -> ir.DomainIR | ir.ProblemIR:
    try:
        return read_file(path)
    except FileNotFoundError:
        raise Trouble(f"{path}: no such file") from None
    except IsADirectoryError:
        raise Trouble(f"{path}: is a directory") from None
    except OSError as e:
        raise Trouble(f"{path}: {e.strerror}") from None


def compare(path_a: Path, path_b: Path, meanings: tuple[dict[str, str], dict[str, str]] = ({}, {})) -> Report:
    """The report of two PDDL files, both domains or both problems (a run directory's files:
    `rundir.layout.domains_to_compare`), with what each side's learned predicates mean
    (`rundir.read.learned_meanings` of the folder each lies in)."""
    x, y = load(path_a), load(path_b)
    if isinstance(x, ir.DomainIR) and isinstance(y, ir.DomainIR):
        return with_meanings(compare_domains(x, y, str(path_a), str(path_b)), x, y, *meanings)
    if isinstance(x, ir.ProblemIR) and isinstance(y, ir.ProblemIR):
        return compare_problems(x, y, str(path_a), str(path_b))
    kinds = {ir.DomainIR: "a domain", ir.ProblemIR: "a problem"}
    raise Trouble(f"{path_a} is {kinds[type(x)]} and {path_b} is {kinds[type(y)]}; compare two domains or two problems")


def with_meanings(report: Report, a: ir.DomainIR, b: ir.DomainIR, mean_a: dict[str, str],
                  mean_b: dict[str, str]) -> Report:
    """The lessons of `report` with each learned predicate's meaning beside it (`rundir.read.learned_meanings`):
    an added one's from the second run, a removed one's from the first, and a predicate of
    both whose meaning was revised as a change."""
    def meaning(entry: Entry) -> Entry:
        name = entry.text.removeprefix("predicate ").lstrip("(").split(" ")[0].rstrip(")")
        said = (mean_b if entry.kind == "added" else mean_a).get(name)
        if not entry.text.startswith("predicate ") or said is None:
            return entry
        return replace(entry, details=(Entry(entry.kind, said, part="means"),))

    lessons = [meaning(e) for e in report.categories.get("lessons", ())]
    both = {n: ps for n, ps in a.predicates if n.startswith(PREDICATE_PREFIX)}
    for name, ps in b.predicates:
        was, now = mean_a.get(name), mean_b.get(name)
        if name in both and both[name] == ps and was is not None and now is not None and was != now:
            lessons.append(Entry("changed", f"predicate {_signature(name, ps)}",
                                 details=(Entry("changed", was, new=now, part="means"),)))
    lessons += [Entry("changed", trouble) for trouble in dict.fromkeys((mean_a.get(""), mean_b.get(""))) if trouble]
    categories = {**report.categories, "lessons": tuple(lessons)}
    return replace(report, categories=categories)


# --------------------------------------------------------------------------
# Output

SIGN = {"added": "+", "removed": "-", "changed": "~"}
_STYLE = {"added": "green", "removed": "red", "changed": "yellow"}


def _entry_line(e: Entry, indent: str, part_width: int = 0) -> Text:
    line = Text(indent)
    if e.part is not None:
        line.append(f"{e.part:<{part_width}} ")
    line.append(f"{SIGN[e.kind]} {e.text}", style=_STYLE[e.kind])
    if e.new is not None:
        line.append("  ->  ")
        line.append(e.new, style=_STYLE[e.kind])
    return line


def human_lines(report: Report) -> list[Text]:
    """The default view: a header, then each category with changes, then the learned variants."""
    if report.equal:
        return []
    lines = [Text(f"--- {report.a}", style="bold red"), Text(f"+++ {report.b}", style="bold green")]
    for category, entries in report.categories.items():
        if entries:
            lines.append(Text(category, style="bold"))
            for e in entries:
                lines.append(_entry_line(e, "  "))
                lines += [_entry_line(d, "      ", 12) for d in e.details]
    if report.variants:
        lines.append(Text("learned variants", style="bold"))
        for parent in sorted({v.parent for v in report.variants}):
            lines.append(Text(f"  {parent}", style="bold"))
            mine = [v for v in report.variants if v.parent == parent]
            width = max(len(v.name) for v in mine)
            for v in mine:
                line = Text("    ")
                line.append(f"{SIGN[v.kind]} {v.name:<{width}}", style=_STYLE[v.kind])
                line.append(f"  {v.summary}")
                where = origin(v.provenance)
                if where:
                    line.append(f"  ({where})", style="dim")
                lines.append(line)
                lines += [_entry_line(d, "        ", 12) for d in v.details]
    return lines


def origin(prov: dict[str, Any]) -> str:
    """`rate=76.5, focused, episode 2, seed 0` from a variant's provenance (`provenance.typed`),
    each value written back as its `; learned:` line has it."""
    def text(v: Any) -> str:
        return "+".join(map(format_value, v)) if isinstance(v, list) else format_value(v)

    words = [f"{text(prov['param'])}={text(prov['value'])}"] if "param" in prov and "value" in prov else []
    words += [prov["mode"]] if "mode" in prov else []
    words += [f"{k} {prov[k]}" for k in ("episode", "seed") if k in prov]
    words += [f"{k}={val}" for k, val in prov.items() if k not in ("parent", "param", "value", "mode", "episode", "seed")]
    return ", ".join(words)


def stat_lines(report: Report) -> list[str]:
    """One line per category that differs: `+added -removed ~changed`."""
    out = []
    counted = list(report.categories.items()) + ([("variants", report.variants)] if report.variants else [])
    for category, entries in counted:
        if entries:
            n = {k: sum(1 for e in entries if e.kind == k) for k in SIGN}
            out.append(f"{category:<13} +{n['added']} -{n['removed']} ~{n['changed']}")
    return out


def unified_lines(report: Report) -> list[str]:
    a, b = report.texts
    return [line.rstrip("\n") for line in difflib.unified_diff(a.splitlines(True), b.splitlines(True), report.a, report.b)]


def as_json(report: Report) -> str:
    return json.dumps(
        {
            "kind": report.kind,
            "a": report.a,
            "b": report.b,
            "equal": report.equal,
            "categories": {k: [e.as_json() for e in v] for k, v in report.categories.items()},
            "variants": [v.as_json() for v in report.variants],
        },
        indent=2,
    )
