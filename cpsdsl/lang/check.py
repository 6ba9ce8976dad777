"""AST -> Model: resolve names and `use` imports, check everything, collect diagnostics.

One pass over all modules reports as many problems as it can find (unknown
and duplicate names, arities, types, bounds, units, novelty targets, import
cycles); a `Model` is built only when there are none.  Nothing in user text
is ever evaluated as Python: groundings become `model` data, interpreted by
`cpsdsl.ground`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from .. import catalog
from .. import model as m
from . import ast
from .diagnostics import Diagnostic, InputError, LangError, did_you_mean
from .parse import parse_text

MODULE_SUFFIX = ".cpsd"
RESERVED_TYPES = (m.ROOT_TYPE, m.LOCATION_TYPE)
ENTITY_PROPS = ("mass", "friction", "restitution")
# Hard bounds that keep the simulation physical: beyond them PyBullet's state turns NaN,
# or a skill's inverse kinematics chases a target it never reaches.
PROPERTY_BOUNDS = {"mass": (0.0, 1000.0, "kg"), "friction": (0.0, 100.0, ""), "restitution": (0.0, 1.0, "")}
RESERVED = ("table", "robot", "floor")  # the world's own bodies: an entity of that name would clash with them
JITTER_PROPS = ("x", "y", "mass", "friction")
ROBOTS = ("panda",)
# The dimension (in catalog.SKILLS) of a skill parameter that takes one of
# several words (`p = a of {a, b}`); every other dimension is a number.
CHOICE = "choice"


def read_source(path: Path, label: str | None = None) -> str:
    """File text, or InputError for anything that is not a readable UTF-8 file.

    Messages name the file as `label` (what the user wrote), else as `path`."""
    shown = label or path
    if not path.exists():
        raise InputError(f"{shown}: no such file")
    if path.is_dir():
        raise InputError(f"{shown}: is a directory, expected a .cps or .cpsd file")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise InputError(f"{shown}: cannot read: {e.strerror}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"{shown}: not a UTF-8 text file (byte {e.start})") from None


def search_dirs(importer: Path, extra: tuple[str, ...] = ()) -> list[Path]:
    """Where `use NAME` looks, in order: the importer's folder, a `domains/` folder
    next to or above it, `--path` folders, then `CPSDSL_PATH`."""
    here = importer.resolve().parent
    dirs = [here]
    for d in (here, *here.parents):
        dirs.append(d / "domains")
    dirs += [Path(p) for p in extra]
    dirs += [Path(p) for p in os.environ.get("CPSDSL_PATH", "").split(os.pathsep) if p]
    return dirs


@dataclass
class Loaded:
    modules: list[ast.Module] = field(default_factory=list)  # dependencies first, the main file last
    sources: dict[str, str] = field(default_factory=dict)
    diags: list[Diagnostic] = field(default_factory=list)
    broken: set[str] = field(default_factory=set)  # files with syntax errors (some items did not parse)


def load_modules(path: Path, extra_path: tuple[str, ...] = ()) -> Loaded:
    """Parse `path` and everything it `use`s, in dependency order."""
    out = Loaded()
    done: set[Path] = set()

    def visit(p: Path, stack: list[Path], file_label: str) -> None:
        text = read_source(p, file_label)
        out.sources[file_label] = text
        module, diags = parse_text(text, file_label)
        out.diags.extend(diags)
        if diags:
            out.broken.add(file_label)
        for use in module.uses:
            target = _find_module(use.name.value, p, extra_path)
            if target is None:
                out.diags.append(Diagnostic(
                    file_label, use.name.span.line, use.name.span.col, f"no domain module `{use.name.value}`",
                    expected=f"a file {use.name.value}{MODULE_SUFFIX}",
                    hint="modules are looked up next to the file, in a domains/ folder next to or above it, "
                         "in --path folders and in CPSDSL_PATH"))
                continue
            if target in stack:
                cycle = " -> ".join(s.stem for s in stack[stack.index(target):] + [target])
                out.diags.append(Diagnostic(file_label, use.name.span.line, use.name.span.col,
                                            f"import cycle: {cycle}", hint="remove one of these `use` lines"))
                continue
            if target not in done:
                try:
                    visit(target, stack + [target], _label(target))
                except InputError as e:
                    out.diags.append(Diagnostic(file_label, use.name.span.line, use.name.span.col, str(e)))
        done.add(p)
        out.modules.append(module)

    main = path.resolve()
    visit(main, [main], str(path))
    return out


def _label(p: Path) -> str:
    try:
        return os.path.relpath(p)
    except ValueError:
        return str(p)


def _find_module(name: str, importer: Path, extra: tuple[str, ...]) -> Path | None:
    for d in search_dirs(importer, extra):
        cand = d / (name + MODULE_SUFFIX)
        if cand.is_file():
            return cand.resolve()
    return None


def load(path: str | Path, extra_path: tuple[str, ...] = ()) -> m.Model:
    """The checked Model of a scenario (or a domain module); LangError on errors."""
    path = Path(path)
    loaded = load_modules(path, extra_path)
    checker = Checker(loaded.modules, str(path), loaded.broken)
    model = checker.run()
    diags = loaded.diags + checker.diags
    if diags:
        raise LangError(diags, loaded.sources)
    return model


# ==========================================================================


class Checker:
    """Builds the Model from modules, recording a diagnostic for every problem."""

    def __init__(self, modules: list[ast.Module], main_file: str, broken: set[str] = frozenset()):
        self.modules = modules
        self.main_file = main_file
        # an item missing from a file with syntax errors may be the one that did not parse:
        # "no goal" / "no header" there would only repeat the syntax error
        self.broken = broken
        self.diags: list[Diagnostic] = []
        self.types: dict[str, m.TypeDef] = {}
        self.type_spans: dict[str, m.Span] = {}
        self.predicates: dict[str, m.Predicate] = {}
        self.pred_decls: dict[str, ast.PredicateDecl] = {}
        self.actions: dict[str, m.Action] = {}
        self.locations: dict[str, m.Location] = {}
        self.regions: dict[str, m.Region] = {}
        self.entities: dict[str, m.Entity] = {}
        self.first: dict[tuple[str, str], m.Span] = {}
        self.subtypes_declared: list[ast.TypeDecl] = []  # parents are checked once all types are known
        self.added_types: dict[str, str] = {}  # entities a novelty adds -> their type
        # entities declared with errors: already reported, so a use of one is not "unknown" again
        self.poisoned: set[str] = set()

    # ---- reporting -------------------------------------------------------
    def error(self, span: m.Span, message: str, expected: str | None = None, hint: str | None = None) -> None:
        self.diags.append(Diagnostic(span.file, span.line, span.col, message, expected, hint))

    def unknown(self, kind: str, name: ast.Name, known) -> None:
        if kind in ("entity", "object") and name.value in self.poisoned:
            return
        self.error(name.span, f"unknown {kind} `{name.value}`", hint=did_you_mean(name.value, known))

    def declare(self, kind: str, name: ast.Name) -> bool:
        """Record a declaration; False (and an error) if the name is taken."""
        key = (kind, name.value)
        if kind in ("entity", "object", "region") and name.value in RESERVED:
            self.error(name.span, f"`{name.value}` is a body of the world itself and cannot name {_a(kind)}",
                       hint=f"call it something else, e.g. `{name.value}_1`")
            return False
        if key in self.first:
            f = self.first[key]
            self.error(name.span, f"duplicate {kind} `{name.value}`", hint=f"first declared at {f.file}:{f.line}:{f.col}")
            return False
        self.first[key] = name.span
        return True

    # ---- driver ------------------------------------------------------------
    def run(self) -> m.Model | None:
        items = [(mod, it) for mod in self.modules for it in mod.items]
        main = self.modules[-1] if self.modules else ast.Module(self.main_file, ())
        header = main.header
        is_scenario = header is not None and header.kind == "scenario"
        for mod in self.modules:
            self._check_header(mod, mod is main)

        for _, it in items:
            if isinstance(it, ast.TypeDecl):
                self._type(it)
        self._type_cycles()
        decls = [it for _, it in items if isinstance(it, ast.PredicateDecl)]
        for it in decls:
            if self.declare("predicate", it.name):
                self.pred_decls[it.name.value] = it
        # world items first: groundings may name entities, locations and regions
        for mod, it in items:
            if isinstance(it, (ast.RobotA, ast.TableA, ast.LocationA, ast.RegionA, ast.EntityDecl,
                               ast.InitDecl, ast.GoalDecl, ast.NoveltyDecl, ast.JitterDecl)) \
                    and (mod is not main or header is not None and not is_scenario):
                self.error(_item_span(it), "only a scenario can describe a world",
                           hint="move this into the scenario (.cps) that uses this module")
        world_items = [it for it in main.items] if is_scenario else []
        for it in world_items:
            if isinstance(it, ast.LocationA):
                self._location(it)
            elif isinstance(it, ast.RegionA):
                self._region(it)
        entity_decls = [it for it in world_items if isinstance(it, ast.EntityDecl)]
        for it in entity_decls:
            if self.declare("entity", it.name):
                self.entities[it.name.value] = None  # placeholder so placements may refer forward
        for it in entity_decls:
            if it.name.value in self.entities and self.entities[it.name.value] is None:
                self.entities[it.name.value] = self._entity(it)
        self.poisoned = {k for k, v in self.entities.items() if v is None}
        self.entities = {k: v for k, v in self.entities.items() if v is not None}
        self._placement_cycles()

        for it in decls:
            if self.pred_decls.get(it.name.value) is it:
                self.predicates[it.name.value] = self._predicate(it)
        self._predicate_cycles(decls)
        for _, it in items:
            if isinstance(it, ast.ActionDecl):
                self._action(it)

        robot, table, init, goal, novelties, jitter = m.Robot("panda"), m.Table(), [], None, [], []
        for it in world_items:
            if isinstance(it, ast.RobotA):
                robot = self._robot(it)
            elif isinstance(it, ast.TableA):
                table = self._table(it)
            elif isinstance(it, ast.InitDecl):
                init.extend(self._fact(f) for f in it.facts)
            elif isinstance(it, ast.GoalDecl):
                if goal is not None:
                    self.error(it.literals[0].predicate.span, "a scenario has one goal", hint="join the goals with `and`")
                goal = tuple(self._ground_literal(lit, "goal") for lit in it.literals)
            elif isinstance(it, ast.NoveltyDecl):
                nov = self._novelty(it)
                if nov:
                    novelties.append(nov)
            elif isinstance(it, ast.JitterDecl):
                jitter.append(self._jitter(it))
        if is_scenario and goal is None and main.file not in self.broken:
            self.error(header.name.span, f"scenario `{header.name.value}` has no goal",
                       expected="a `goal` item, e.g. `goal cooking(cup)`")
        if self.diags:
            return None
        domain_names = [mod.header.name.value for mod in self.modules[:-1] if mod.header and mod.header.kind == "domain"]
        name = header.name.value if header else Path(self.main_file).stem
        if not is_scenario:
            domain = name
        else:
            domain = domain_names[0] if len(domain_names) == 1 else f"{name}-domain"
        return m.Model(
            name=name,
            domain=domain,
            types=tuple(self.types.values()),
            predicates=tuple(self.predicates.values()),
            actions=tuple(self.actions.values()),
            robot=robot,
            table=table,
            locations=tuple(self.locations.values()),
            regions=tuple(self.regions.values()),
            entities=tuple(self.entities.values()),
            problem=m.Problem(tuple(f for f in init if f), tuple(goal or ())),
            novelties=tuple(novelties),
            jitter=tuple(j for j in jitter if j),
            source=self.main_file,
        )

    def _check_header(self, mod: ast.Module, is_main: bool) -> None:
        headers = [i for i in mod.items if isinstance(i, ast.Header)]
        for extra in headers[1:]:
            self.error(extra.name.span, "a file has one `domain` or `scenario` line; this is a second one")
        h = headers[0] if headers else None
        if h is None:
            if mod.file not in self.broken:
                span = _item_span(mod.items[0]) if mod.items else m.Span(mod.file, 1, 1)
                self.error(span, "the file does not say what it is" if mod.items else "the file is empty",
                           expected="`scenario NAME` or `domain NAME` as its first item")
            return
        if not is_main and h.kind != "domain":
            self.error(h.name.span, f"`{h.name.value}` is a scenario, not a domain module",
                       hint="only domain modules (`domain NAME`, .cpsd files) can be used")
        if is_main and mod.file.endswith(".cps") and h.kind != "scenario":
            self.error(h.name.span, "a .cps file holds a scenario", expected="`scenario NAME`",
                       hint="domain modules are .cpsd files")

    # ---- types -------------------------------------------------------------
    def _type(self, it: ast.TypeDecl) -> None:
        if it.name.value in RESERVED_TYPES:
            self.error(it.name.span, f"`{it.name.value}` is a built-in type and cannot be declared")
            return
        if not self.declare("type", it.name):
            return
        self.types[it.name.value] = m.TypeDef(it.name.value, it.parent.value if it.parent else m.ROOT_TYPE)
        self.type_spans[it.name.value] = it.name.span
        if it.parent:
            self.subtypes_declared.append(it)

    def _type_cycles(self) -> None:
        for it in self.subtypes_declared:
            parent = it.parent.value
            if parent not in self.types and parent != m.ROOT_TYPE:
                self.unknown("type", it.parent, list(self.types) + [m.ROOT_TYPE])
                self.types[it.name.value] = m.TypeDef(it.name.value, m.ROOT_TYPE)
        for name in list(self.types):
            seen, cur = [name], self.types[name].parent
            while cur in self.types:
                if cur in seen:
                    self.error(self.type_spans[name], f"type `{name}` is its own ancestor",
                               hint="types form a tree: " + " : ".join(seen + [cur]))
                    self.types[name] = m.TypeDef(name, m.ROOT_TYPE)
                    break
                seen.append(cur)
                cur = self.types[cur].parent

    def known_type(self, name: ast.Name, allow_location: bool = True) -> bool:
        ok = name.value in self.types or name.value == m.ROOT_TYPE or (allow_location and name.value == m.LOCATION_TYPE)
        if not ok:
            self.unknown("type", name, list(self.types) + list(RESERVED_TYPES))
        return ok

    def is_subtype(self, t: str, ancestor: str) -> bool:
        if ancestor == m.ROOT_TYPE or t == ancestor:
            return True
        seen = set()
        while t in self.types and t not in seen:
            seen.add(t)
            t = self.types[t].parent
            if t == ancestor:
                return True
        return False

    def _params(self, params: tuple[ast.ParamA, ...], what: str) -> dict[str, str]:
        env: dict[str, str] = {}
        for p in params:
            if p.name.value in env:
                self.error(p.name.span, f"duplicate parameter `{p.name.value}` of {what}")
                continue
            env[p.name.value] = p.type.value if self.known_type(p.type) else m.ROOT_TYPE
        return env

    # ---- predicates and groundings -------------------------------------------
    def _predicate(self, it: ast.PredicateDecl) -> m.Predicate:
        env = self._params(it.params, f"predicate `{it.name.value}`")
        g = self.grounding(it.grounding, env)
        return m.Predicate(it.name.value, tuple(m.Param(k, v) for k, v in env.items()), g, it.name.span)

    def _predicate_cycles(self, decls) -> None:
        """Groundings may use other predicates, but not in a circle."""
        uses = {d.name.value: {c.name.value for c in _calls(d.grounding) if c.name.value in self.pred_decls}
                for d in decls if self.pred_decls.get(d.name.value) is d}
        for d in decls:
            name = d.name.value
            stack, seen = [name], set()
            while stack:
                cur = stack.pop()
                for nxt in uses.get(cur, ()):
                    if nxt == name:
                        self.error(d.name.span, f"the grounding of `{name}` depends on itself",
                                   hint="a grounding may use other predicates, but not recursively")
                        stack = []
                        break
                    if nxt not in seen:
                        seen.add(nxt)
                        stack.append(nxt)

    def grounding(self, g: ast.GNode, env: dict[str, str]) -> m.Grounding:
        if isinstance(g, ast.GConstA):
            return m.GTrue() if g.value else m.GFalse()
        if isinstance(g, ast.GNotA):
            return m.GNot(self.grounding(g.body, env))
        if isinstance(g, ast.GLatchedA):
            return m.GLatched(self.grounding(g.body, env))
        if isinstance(g, ast.GAndA):
            return m.GAnd(tuple(self.grounding(i, env) for i in g.items))
        if isinstance(g, ast.GOrA):
            return m.GOr(tuple(self.grounding(i, env) for i in g.items))
        if isinstance(g, ast.GQuantA):
            var = g.var.name.value
            if var in env:
                self.error(g.var.name.span, f"`{var}` is already bound here", hint="pick another variable name")
            t = g.var.type.value if self.known_type(g.var.type) else m.ROOT_TYPE
            body = self.grounding(g.body, {**env, var: t})
            cls = m.GExists if g.kind == "exists" else m.GForall
            return cls(m.Param(var, t), body)
        if isinstance(g, ast.GCompareA):
            name = g.call.name
            if name.value not in catalog.MEASURES:
                hint = did_you_mean(name.value, catalog.MEASURES)
                if name.value in catalog.RELATIONS or name.value in self.pred_decls:
                    hint = f"`{name.value}` is true or false, not a number; measures are " + ", ".join(catalog.MEASURES)
                self.error(name.span, f"unknown measure `{name.value}`", hint=hint)
                return m.GFalse()
            args = self._relation_args(name, g.call.args, catalog.MEASURES[name.value].args, env)
            return m.GCompare(name.value, args, g.op, g.value.value)
        if isinstance(g, ast.GCallA):
            name = g.name
            if name.value in catalog.RELATIONS:
                sig = catalog.RELATIONS[name.value]
                return m.GRel(name.value, self._relation_args(name, g.args, sig.args, env))
            if name.value in self.pred_decls:
                return self._pred_use(g, env)
            if name.value in catalog.MEASURES:
                self.error(name.span, f"`{name.value}` is a measure: compare it with a number",
                           hint=f"for example `{catalog.MEASURES[name.value].example}`")
                return m.GFalse()
            self.error(name.span, f"unknown relation or predicate `{name.value}`",
                       hint=did_you_mean(name.value, list(catalog.RELATIONS) + list(self.pred_decls)))
            return m.GFalse()
        raise TypeError(g)

    def _pred_use(self, g: ast.GCallA, env) -> m.Grounding:
        decl = self.pred_decls[g.name.value]
        if len(g.args) != len(decl.params):
            self._arity(g.name, len(decl.params), len(g.args), "predicate")
            return m.GFalse()
        terms = []
        for arg, par in zip(g.args, decl.params):
            if isinstance(arg, ast.Number):
                self.error(arg.span, f"`{g.name.value}` takes objects, not numbers", expected=_a(f"`{par.type.value}`"))
                return m.GFalse()
            t = self._term_type(arg, env)
            if t is None:
                return m.GFalse()
            if not self.is_subtype(t, par.type.value) and not self.is_subtype(par.type.value, t):
                self._type_mismatch(arg, t, g.name.value, par.type.value)
            terms.append(m.Var(arg.value) if arg.value in env else m.Const(arg.value))
        return m.GPred(g.name.value, tuple(terms))

    def _term_type(self, arg: ast.Name, env) -> str | None:
        if arg.value in env:
            return env[arg.value]
        if arg.value in self.entities:
            return self._entity_type(arg.value)
        if arg.value in self.locations:
            return m.LOCATION_TYPE
        if arg.value in self.poisoned:
            return None
        self.error(arg.span, f"unknown variable or object `{arg.value}`",
                   hint=did_you_mean(arg.value, list(env) + list(self.entities) + list(self.locations)))
        return None

    def _entity_type(self, name: str) -> str:
        e = self.entities.get(name)
        return e.type if e is not None else self.added_types.get(name, m.ROOT_TYPE)

    def _relation_args(self, name: ast.Name, args, kinds, env) -> tuple[m.Term, ...]:
        if len(args) != len(kinds):
            self._arity(name, len(kinds), len(args), "relation" if name.value in catalog.RELATIONS else "measure")
            return tuple(m.Num(0.0) for _ in kinds)
        out = []
        for arg, kind in zip(args, kinds):
            out.append(self._relation_arg(name.value, arg, kind, env))
        return tuple(out)

    def _relation_arg(self, rel: str, arg, kind: str, env) -> m.Term:
        words = {"number": "a number", "entity": "an entity", "place": "an entity or a location",
                 "region": "a region or an entity", "support": "an entity, `table` or `floor`",
                 "other": "an entity or `robot`", "word": "a name (e.g. a joint)"}
        if kind == "number":
            if not isinstance(arg, ast.Number):
                self.error(arg.span, f"argument of `{rel}` must be a number", expected=words[kind])
                return m.Num(0.0)
            return m.Num(arg.value)
        if isinstance(arg, ast.Number):
            self.error(arg.span, f"argument of `{rel}` must not be a number", expected=words[kind])
            return m.Num(0.0)
        if kind == "word":
            return m.Str(arg.value)
        v = arg.value
        if v in env:
            is_loc = env[v] == m.LOCATION_TYPE
            if is_loc and kind not in ("place",):
                self.error(arg.span, f"`{v}` is a location; `{rel}` expects {words[kind]} here", expected=words[kind])
            return m.Var(v)
        if v in self.entities:
            return m.Const(v)
        if v in self.locations and kind == "place":
            return m.Const(v)
        if v in self.regions and kind == "region":
            return m.Const(v)
        if v in catalog.SUPPORT_WORDS and kind == "support":
            return m.Const(v)
        if v == catalog.ROBOT_WORD and kind == "other":
            return m.Const(v)
        if v in self.poisoned:
            return m.Const(v)
        known = list(env) + list(self.entities)
        known += {"place": list(self.locations), "region": list(self.regions),
                  "support": list(catalog.SUPPORT_WORDS), "other": [catalog.ROBOT_WORD]}.get(kind, [])
        self.error(arg.span, f"unknown variable or object `{v}` in `{rel}`", expected=words[kind],
                   hint=did_you_mean(v, known))
        return m.Const(v)

    def _arity(self, name: ast.Name, want: int, got: int, kind: str) -> None:
        self.error(name.span, f"{kind} `{name.value}` takes {want} argument{'s' if want != 1 else ''}, not {got}")

    def _type_mismatch(self, arg: ast.Name, got: str, pred: str, want: str) -> None:
        self.error(arg.span, f"type mismatch: `{arg.value}` is {_a(f'`{got}`')}, but `{pred}` expects {_a(f'`{want}`')} here")

    # ---- actions -----------------------------------------------------------------
    def _action(self, it: ast.ActionDecl) -> None:
        if not self.declare("action", it.name):
            return
        env = self._params(it.params, f"action `{it.name.value}`")
        ctrl = self._controller(it.controller, env)
        pre = tuple(self._action_literal(lit, env) for lit in it.pre)
        eff = tuple(self._action_literal(lit, env) for lit in it.eff)
        self.actions[it.name.value] = m.Action(
            it.name.value, tuple(m.Param(k, v) for k, v in env.items()), tuple(p for p in pre if p),
            tuple(e for e in eff if e), ctrl, it.name.span)

    def _controller(self, c: ast.ControllerA, env) -> m.Controller:
        sig = catalog.SKILLS.get(c.skill.value)
        if sig is None:
            self.unknown("skill", c.skill, catalog.SKILLS)
            return m.Controller(c.skill.value)
        roles = []
        for role, par in c.roles:
            if role.value in {r for r, _ in roles}:
                self.error(role.span, f"role `{role.value}` is bound twice")
            elif role.value not in sig.roles:
                self.error(role.span, f"skill `{c.skill.value}` has no role `{role.value}`",
                           expected=" or ".join(f"`{r}`" for r in sig.roles) or "no roles",
                           hint=did_you_mean(role.value, sig.roles))
            elif par.value not in env:
                self.error(par.span, f"`{par.value}` is not a parameter of this action",
                           hint=did_you_mean(par.value, env))
            elif env[par.value] == m.LOCATION_TYPE:
                self.error(par.span, f"role `{role.value}` needs an entity, and `{par.value}` is a location")
            else:
                roles.append((role.value, par.value))
        bound = {r for r, _ in roles}
        misnamed = any(x.value not in sig.roles for x, _ in c.roles)  # already reported: no second error for it
        for r in sig.roles:
            if r not in bound and r not in {x.value for x, _ in c.roles} and not misnamed:
                self.error(c.skill.span, f"skill `{c.skill.value}` needs its role `{r}` bound to a parameter",
                           hint=f"write `controller {c.skill.value}({r} = PARAM)`")
        specs, seen = [], set()
        for ps in c.params:
            if ps.name.value in seen:
                self.error(ps.name.span, f"duplicate controller parameter `{ps.name.value}`")
                continue
            seen.add(ps.name.value)
            if ps.name.value not in sig.params:
                self.error(ps.name.span, f"skill `{c.skill.value}` has no parameter `{ps.name.value}`",
                           expected=", ".join(f"`{p}`" for p in sig.params) or "no parameters",
                           hint=did_you_mean(ps.name.value, sig.params))
                continue
            spec = self._pspec(ps, sig.params[ps.name.value], c.skill.value)
            if spec:
                specs.append(spec)
        return m.Controller(c.skill.value, tuple(roles), tuple(specs))

    def _pspec(self, ps: ast.PSpecA, dimension: str, skill: str) -> m.ParamSpec | None:
        if ps.kind == "discrete" and dimension != CHOICE:
            self.error(ps.default.span, f"`{ps.name.value}` of skill `{skill}` is {_a(dimension)}, not a choice of words",
                       expected=f"a number, a unit and a range: `{ps.name.value} = NUMBER {_unit_of(dimension)} in [LOWER, UPPER]`")
            return None
        if ps.kind == "continuous" and dimension == CHOICE:
            self.error(ps.default.span, f"`{ps.name.value}` of skill `{skill}` is a choice of words, not a number",
                       expected=f"`{ps.name.value} = WORD of {{WORD, ...}}`")
            return None
        if ps.kind == "discrete":
            choices = [c.value for c in ps.choices]
            for i, c in enumerate(ps.choices):
                if c.value in choices[:i]:
                    self.error(c.span, f"choice `{c.value}` is listed twice")
            if not isinstance(ps.default, ast.Name) or ps.default.value not in choices:
                d = ps.default
                self.error(d.span, f"default `{getattr(d, 'value', d)}` is not one of the choices",
                           expected=" or ".join(f"`{c}`" for c in choices))
                return None
            return m.ParamSpec(ps.name.value, "discrete", ps.default.value, choices=tuple(dict.fromkeys(choices)))
        unit = None
        if ps.unit is not None:
            unit = ps.unit.value
            if unit not in catalog.UNITS:
                self.error(ps.unit.span, f"unknown unit `{unit}`", expected=", ".join(sorted(catalog.UNITS)),
                           hint=did_you_mean(unit, catalog.UNITS))
                return None
            if catalog.UNITS[unit][1] != dimension:
                self.error(ps.unit.span, f"`{unit}` measures {catalog.UNITS[unit][1]}, but `{ps.name.value}` is {_a(dimension)}",
                           expected=", ".join(u for u, (_, dim) in catalog.UNITS.items() if dim == dimension))
                return None
        lo, hi, d = ps.lower.value, ps.upper.value, ps.default.value
        if lo == hi:
            self.error(ps.lower.span, f"empty range [{lo:g}, {hi:g}] for `{ps.name.value}`",
                       hint="a parameter that cannot vary needs no range; give lower < upper")
            return None
        if lo > hi:
            self.error(ps.lower.span, f"inverted range [{lo:g}, {hi:g}] for `{ps.name.value}`",
                       hint=f"write [{hi:g}, {lo:g}]")
            return None
        if not lo <= d <= hi:
            self.error(ps.default.span, f"default {d:g} of `{ps.name.value}` is outside its range [{lo:g}, {hi:g}]")
            return None
        return m.ParamSpec(ps.name.value, "continuous", d, lo, hi, unit)

    def _action_literal(self, lit: ast.LiteralA, env) -> m.Literal | None:
        return self._literal(lit, env, "action")

    def _literal(self, lit: ast.LiteralA, env, where: str) -> m.Literal | None:
        name = lit.predicate
        decl = self.pred_decls.get(name.value)
        if decl is None:
            hint = did_you_mean(name.value, self.pred_decls)
            if name.value in catalog.RELATIONS and not hint:
                hint = f"`{name.value}` is a built-in relation; declare a predicate grounded in it"
            self.error(name.span, f"unknown predicate `{name.value}`" + (" in the goal" if where == "goal" else ""), hint=hint)
            return None
        if len(lit.args) != len(decl.params):
            self._arity(name, len(decl.params), len(lit.args), "predicate")
            return None
        for arg, par in zip(lit.args, decl.params):
            if where == "action":
                if arg.value not in env:
                    self.error(arg.span, f"`{arg.value}` is not a parameter of this action", hint=did_you_mean(arg.value, env))
                    return None
                t = env[arg.value]
            else:
                t = self._object_type(arg)
                if t is None:
                    return None
            if not self.is_subtype(t, par.type.value):
                self._type_mismatch(arg, t, name.value, par.type.value)
                return None
        return m.Literal(name.value, tuple(a.value for a in lit.args), lit.positive)

    def _object_type(self, arg: ast.Name) -> str | None:
        if arg.value in self.entities:
            return self.entities[arg.value].type
        if arg.value in self.locations:
            return m.LOCATION_TYPE
        self.unknown("object", arg, list(self.entities) + list(self.locations))
        return None

    def _ground_literal(self, lit: ast.LiteralA, where: str) -> m.Literal | None:
        return self._literal(lit, {}, where)

    def _fact(self, lit: ast.LiteralA) -> m.Fact | None:
        checked = self._literal(lit, {}, "init")
        return m.Fact(checked.predicate, checked.args) if checked else None

    # ---- the world -----------------------------------------------------------------
    def _robot(self, it: ast.RobotA) -> m.Robot:
        if it.name.value not in ROBOTS:
            self.error(it.name.span, f"unknown robot `{it.name.value}`", expected=" or ".join(f"`{r}`" for r in ROBOTS),
                       hint=did_you_mean(it.name.value, ROBOTS))
        x, y = self._xy(it.at, it.name.span) if it.at else (0.0, 0.0)
        return m.Robot(it.name.value, x, y)

    def _xy(self, coord: tuple[ast.Number, ...], span: m.Span, what: str = "a position has 2 coordinates (x, y)") -> tuple[float, float]:
        if len(coord) != 2:
            self.error(coord[0].span if coord else span, f"{what}, not {len(coord)}")
            return 0.0, 0.0
        for c in coord:
            if not abs(c.value) <= catalog.WORKSPACE_M:
                self.error(c.span, f"{c.value:g} m is outside the workspace",
                           expected=f"a coordinate within ±{catalog.WORKSPACE_M:g} m (the arm reaches 0.8 m)")
                return 0.0, 0.0
        return coord[0].value, coord[1].value

    def _property(self, span: m.Span, key: str, value: float, what: str = "") -> bool:
        """Is `value` a physical `key` (mass, friction, restitution)?  An error if not."""
        lo, hi, unit = PROPERTY_BOUNDS[key]
        if key == "mass" and not value > lo:
            self.error(span, f"mass{what} must be positive (kg)", hint="a body that must not move is `static`")
        elif not lo <= value <= hi:
            self.error(span, f"{key} of {value:g}{what} is not physical", expected=f"a value in [{lo:g}, {hi:g}]{' ' + unit if unit else ''}")
        else:
            return True
        return False

    def _table(self, it: ast.TableA) -> m.Table:
        t = m.Table()
        values = {}
        for key, nums, span in it.props:
            if key in values:
                self.error(span, f"table `{key}` given twice")
            if key in ("at", "size"):
                values[key] = self._xy(nums, span, "the table's size has 2 values (sx, sy)" if key == "size"
                                       else "a position has 2 coordinates (x, y)")
                if key == "size" and len(nums) == 2 and min(values[key]) <= 0:
                    self.error(span, "the table's size must be positive")
            else:
                values[key] = nums[0].value
                if key == "height" and not 0 < values[key] <= catalog.WORKSPACE_M:
                    self.error(span, "the table's height must be positive" if values[key] <= 0 else
                               f"a table {values[key]:g} m high is outside the workspace ({catalog.WORKSPACE_M:g} m)")
                elif key == "friction":
                    self._property(span, "friction", values[key], " of the table")
        x, y = values.get("at", (t.x, t.y))
        sx, sy = values.get("size", (t.sx, t.sy))
        return m.Table(x, y, sx, sy, values.get("height", t.height), values.get("friction", t.friction))

    def _location(self, it: ast.LocationA) -> None:
        if it.name.value in self.regions:
            self.error(it.name.span, f"`{it.name.value}` is already a region")
        elif self.declare("object", it.name):
            x, y = self._xy(it.coord, it.span)
            self.locations[it.name.value] = m.Location(it.name.value, x, y)

    def _region(self, it: ast.RegionA) -> None:
        if it.name.value in self.locations:
            self.error(it.name.span, f"`{it.name.value}` is already a location")
        elif self.declare("region", it.name):
            (x0, y0), (x1, y1) = self._xy(it.lo, it.span), self._xy(it.hi, it.span)
            if len(it.lo) == len(it.hi) == 2 and (x0 >= x1 or y0 >= y1):
                self.error(it.span, f"region `{it.name.value}` is empty or inverted", hint="write (x0, y0) .. (x1, y1) with x0 < x1, y0 < y1")
            self.regions[it.name.value] = m.Region(it.name.value, x0, y0, x1, y1)

    def _entity(self, it: ast.EntityDecl, extra_names=()) -> m.Entity | None:
        if it.name.value in self.locations:
            self.error(it.name.span, f"`{it.name.value}` is already a location")
        elif it.name.value in self.regions:
            self.error(it.name.span, f"`{it.name.value}` is already a region")
        ok = True
        if it.type.value == m.LOCATION_TYPE:
            self.error(it.type.span, "an entity cannot have the type `location`", hint="declare places with `location NAME = (x, y)`")
            ok = False
        elif not self.known_type(it.type, allow_location=False):
            ok = False
        shape = self._shape(it.shape)
        kw: dict = {}
        placement = None
        for prop in it.props:
            key = prop.key
            if key in ("at_location", "at_xy", "on"):
                if placement is not None:
                    self.error(prop.span, f"entity `{it.name.value}` is placed twice")
                if key == "at_location":
                    if prop.value.value not in self.locations:
                        self.unknown("location", prop.value, self.locations)
                    placement = m.Placement("location", prop.value.value)
                elif key == "at_xy":
                    x, y = self._xy(prop.value, prop.span)
                    placement = m.Placement("xy", x=x, y=y)
                else:
                    target = prop.value.value
                    if target == it.name.value:
                        self.error(prop.value.span, f"entity `{target}` cannot stand on itself")
                    elif target not in self.entities and target not in extra_names:
                        self.unknown("entity", prop.value, self.entities)
                    placement = m.Placement("on", target)
                continue
            name = {"color_name": "color", "color_rgb": "color"}.get(key, key)
            if name in kw:
                self.error(prop.span, f"`{name}` of entity `{it.name.value}` given twice")
            if key == "static":
                kw["static"] = True
            elif key == "color_name":
                if prop.value.value not in catalog.COLORS:
                    self.unknown("colour", prop.value, catalog.COLORS)
                else:
                    kw["color"] = catalog.COLORS[prop.value.value]
            elif key == "color_rgb":
                vals = [n.value for n in prop.value]
                if len(vals) not in (3, 4) or not all(0 <= v <= 1 for v in vals):
                    self.error(prop.span, "a colour is (r, g, b) or (r, g, b, a) with values in [0, 1]")
                else:
                    kw["color"] = tuple(vals) + ((1.0,) if len(vals) == 3 else ())
            else:
                v = prop.value.value
                if self._property(prop.value.span, key, v):
                    kw[key] = v
        if placement is None:
            self.error(it.name.span, f"entity `{it.name.value}` has no place",
                       expected="`at LOCATION`, `at (x, y)` or `on ENTITY`")
            ok = False
        if not ok or shape is None:
            return None
        return m.Entity(it.name.value, it.type.value, shape, placement, span=it.name.span, **kw)

    def _shape(self, s: ast.ShapeA) -> m.Shape | None:
        kind = s.kind.value
        if kind not in catalog.SHAPES:
            self.unknown("shape", s.kind, catalog.SHAPES)
            return None
        names = catalog.SHAPES[kind]
        if len(s.args) != len(names):
            self.error(s.kind.span, f"shape `{kind}` takes {len(names)} size{'s' if len(names) != 1 else ''} "
                       f"({', '.join(names)}), not {len(s.args)}")
            return None
        dims = []
        for (key, num), want in zip(s.args, names):
            if key is not None and key.value != want:
                self.error(key.span, f"shape `{kind}` has no size `{key.value}` here", expected=f"`{want}`",
                           hint=f"sizes of `{kind}` come in the order {', '.join(names)}")
                return None
            if num.value <= 0:
                self.error(num.span, "sizes must be positive (m)")
                return None
            dims.append((want, num.value))
        return m.Shape(kind, tuple(dims))

    def _placement_cycles(self) -> None:
        for name, e in self.entities.items():
            seen, cur = [name], e
            while cur is not None and cur.placement.kind == "on":
                nxt = cur.placement.ref
                if nxt in seen:
                    self.error(e.span, f"entity `{name}` stands on itself through " + " on ".join(seen + [nxt]))
                    break
                seen.append(nxt)
                cur = self.entities.get(nxt)

    # ---- novelties --------------------------------------------------------------------
    def _novelty(self, it: ast.NoveltyDecl) -> m.Novelty | None:
        if not self.declare("novelty", it.name):
            return None
        changes = []
        present = set(self.entities) | self.poisoned
        added: dict[str, m.Entity] = {}
        for ch in it.changes:
            if isinstance(ch, ast.SetPropA):
                if ch.entity.value not in present:
                    self.error(ch.entity.span, f"novelty changes `{ch.entity.value}`, which is not an entity of the scenario",
                               hint=did_you_mean(ch.entity.value, present))
                elif ch.prop.value not in ENTITY_PROPS:
                    self.error(ch.prop.span, f"`{ch.prop.value}` is not a property a novelty can change",
                               expected=", ".join(f"`{p}`" for p in ENTITY_PROPS), hint=did_you_mean(ch.prop.value, ENTITY_PROPS))
                elif ch.scale and not 0 < ch.value.value < float("inf"):
                    self.error(ch.value.span, f"a factor on {ch.prop.value} must be positive")
                elif self._property(ch.value.span, ch.prop.value, self._scaled(ch), " after the novelty"):
                    changes.append(m.SetProperty(ch.entity.value, ch.prop.value, ch.value.value, ch.scale))
            elif isinstance(ch, ast.AddEntityA):
                name = ch.entity.name
                if name.value in present or name.value in self.locations:
                    self.error(name.span, f"novelty adds `{name.value}`, but that name is taken")
                    continue
                e = self._entity(ch.entity, extra_names=tuple(added))
                if e:
                    added[name.value] = e
                    present.add(name.value)
                    self.added_types[name.value] = e.type
                    changes.append(m.AddEntity(e))
            elif isinstance(ch, ast.RemoveEntityA):
                if ch.name.value not in present:
                    self.error(ch.name.span, f"novelty removes `{ch.name.value}`, which is not an entity of the scenario",
                               hint=did_you_mean(ch.name.value, present))
                else:
                    present.discard(ch.name.value)
                    changes.append(m.RemoveEntity(ch.name.value))
            elif isinstance(ch, ast.RedefineA):
                r = self._redefine(ch, added)
                if r:
                    changes.append(r)
            elif isinstance(ch, ast.ControllerChangeA):
                a = self.actions.get(ch.action.value)
                if a is None:
                    self.unknown("action", ch.action, self.actions)
                elif ch.param.value not in {p.name for p in a.controller.params}:
                    self.error(ch.param.span, f"action `{ch.action.value}` has no controller parameter `{ch.param.value}`",
                               hint=did_you_mean(ch.param.value, [p.name for p in a.controller.params]))
                elif a.controller.spec(ch.param.value).kind != "continuous":
                    self.error(ch.param.span, f"`{ch.param.value}` is discrete; only numeric parameters can be changed")
                elif ch.scale and not 0 < ch.value.value < float("inf"):
                    self.error(ch.value.span, "a factor on a controller parameter must be positive",
                               hint="the world clamps what it executes into the declared range")
                elif not ch.scale and not (spec := a.controller.spec(ch.param.value)).lower <= ch.value.value <= spec.upper:
                    self.error(ch.value.span, f"{ch.value.value:g} is outside the declared range of `{ch.action.value}.{ch.param.value}`",
                               expected=f"a value in [{spec.lower:g}, {spec.upper:g}]{' ' + spec.unit if spec.unit else ''}",
                               hint="a novelty changes how the world executes a controller, within what the controller can do")
                else:
                    changes.append(m.ControllerChange(ch.action.value, ch.param.value, ch.value.value, ch.scale))
        return m.Novelty(it.name.value, it.description, tuple(changes), it.name.span)

    def _scaled(self, ch: ast.SetPropA) -> float:
        """The property's value once the novelty applies (`*=` scales the entity's own)."""
        if not ch.scale:
            return ch.value.value
        e = self.entities.get(ch.entity.value)
        return getattr(e, ch.prop.value) * ch.value.value if e else ch.value.value

    def _redefine(self, ch: ast.RedefineA, added: dict[str, m.Entity]) -> m.Redefine | None:
        pred = self.predicates.get(ch.name.value)
        if pred is None:
            self.error(ch.name.span, f"novelty redefines `{ch.name.value}`, which is not a predicate",
                       hint=did_you_mean(ch.name.value, self.predicates))
            return None
        if len(ch.params) != len(pred.params):
            self._arity(ch.name, len(pred.params), len(ch.params), "predicate")
            return None
        for new, old in zip(ch.params, pred.params):
            if new.type.value != old.type:
                self.error(new.type.span, f"`{ch.name.value}` is declared with {_a(f'`{old.type}`')} here, not {_a(f'`{new.type.value}`')}")
                return None
        saved = dict(self.entities)
        self.entities.update(added)  # a hidden rule may involve entities the novelty adds
        try:
            env = {p.name.value: p.type.value for p in ch.params}
            return m.Redefine(ch.name.value, self.grounding(ch.grounding, env))
        finally:
            self.entities = saved

    def _jitter(self, it: ast.JitterDecl) -> m.Jitter | None:
        if it.entity.value not in self.entities:
            self.unknown("entity", it.entity, self.entities)
            if it.entity.value not in self.poisoned:
                return None
        if it.prop.value not in JITTER_PROPS:
            self.error(it.prop.span, f"cannot jitter `{it.prop.value}`", expected=", ".join(f"`{p}`" for p in JITTER_PROPS))
            return None
        amount = it.amount.value / 100 if it.percent else it.amount.value
        if amount <= 0:
            self.error(it.amount.span, "a jitter amount must be positive")
            return None
        # what sim.jitter would refuse at run time is refused here
        e = self.entities.get(it.entity.value)
        if it.prop.value in ("x", "y") and e is not None and e.placement.kind == "on":
            self.error(it.prop.span, f"cannot jitter `{it.entity.value}.{it.prop.value}`: it stands on `{e.placement.ref}`",
                       hint=f"jitter its support instead (`{e.placement.ref}.{it.prop.value}`)")
            return None
        if it.prop.value in ("mass", "friction") and amount >= 1:
            self.error(it.amount.span, f"a jitter of {it.prop.value} is relative and must stay below 100%",
                       hint=f"`+- {it.amount.value:g}{' %' if it.percent else ''}` could make it zero or negative")
            return None
        return m.Jitter(it.entity.value, it.prop.value, amount)


def _unit_of(dimension: str) -> str:
    """The first catalogued unit of a dimension (for examples in messages)."""
    return next((u for u, (_, dim) in catalog.UNITS.items() if dim == dimension), "")


def _a(word: str) -> str:
    """`word` with its indefinite article ("an angle", "a `lid`", "an `item`")."""
    return ("an " if word.lstrip("`")[:1] in tuple("aeiou") else "a ") + word


def _calls(g):
    """Every GCallA inside a grounding AST."""
    stack = [g]
    while stack:
        n = stack.pop()
        if isinstance(n, ast.GCallA):
            yield n
        elif isinstance(n, ast.GCompareA):
            yield n.call
        elif isinstance(n, (ast.GNotA, ast.GLatchedA, ast.GQuantA)):
            stack.append(n.body)
        elif isinstance(n, (ast.GAndA, ast.GOrA)):
            stack.extend(n.items)


def _item_span(it) -> m.Span:
    for attr in ("name", "entity", "literals", "facts", "props"):
        v = getattr(it, attr, None)
        if isinstance(v, ast.Name):
            return v.span
        if isinstance(v, ast.EntityDecl):
            return v.name.span
        if isinstance(v, tuple) and v:
            first = v[0]
            if isinstance(first, ast.LiteralA):
                return first.predicate.span
            if isinstance(first, tuple):
                return first[2]
    return m.Span("?", 1, 1)
