"""The state the checking phases share, and how they report problems.

Checking is split by phase (`check.PHASES`), but the phases are not
independent: each resolves names that later ones look up (types, predicates,
entities...).  One `Checker` carries that state from phase to phase and
collects every phase's diagnostics, so one pass reports as many problems as it
can find; its reporting helpers keep the wording of shared messages in one place.
"""

from __future__ import annotations

from pathlib import Path

from ... import assets
from ... import model as m
from ...diagnostics import Diagnostic, did_you_mean
from .. import ast

RESERVED = ("table", "robot", "floor")  # the world's own bodies: an entity of that name would clash with them
# The words of PDDL a name could spell (lower case, no `-`): the keywords of cpsdsl's PDDL
# grammar (pddl/pddl.lark) and of the strict `pddl` package (pddl.parser.symbols), and `number`,
# PDDL's numeric type.  A name spelt so compiles to PDDL a strict parser refuses; a test
# holds this list to both grammars.
PDDL_KEYWORDS = frozenset({"and", "assign", "decrease", "define", "domain", "either", "exists", "forall", "imply",
                           "increase", "maximize", "minimize", "not", "number", "object", "oneof", "or", "problem",
                           "when"})
PDDL_KINDS = ("action", "predicate", "type", "entity", "object", "scenario", "domain")  # names that reach PDDL


class Checker:
    """What the phases have resolved so far, and the diagnostics they recorded."""

    def __init__(self, modules: list[ast.Module], main_file: str, broken: frozenset[str] | set[str] = frozenset(),
                 asset_dirs: list[Path] | None = None):
        self.modules = modules
        self.main_file = main_file
        self.asset_dirs = assets.search_dirs(Path(main_file)) if asset_dirs is None else asset_dirs
        # an item missing from a file with syntax errors may be the one that did not parse:
        # "no goal" / "no header" there would only repeat the syntax error
        self.broken = broken
        self.diags: list[Diagnostic] = []  # errors: no Model is built when there is one
        self.warnings: list[Diagnostic] = []  # what the scenario may mean (a body a novelty puts off the table)
        self.types: dict[str, m.TypeDef] = {}
        self.type_spans: dict[str, m.Span] = {}
        self.predicates: dict[str, m.Predicate] = {}
        self.pred_decls: dict[str, ast.PredicateDecl] = {}
        self.actions: dict[str, m.Action] = {}
        self.locations: dict[str, m.Location] = {}
        self.regions: dict[str, m.Region] = {}
        self.entities: dict[str, m.Entity] = {}
        self.first: dict[tuple[str, str], m.Span] = {}
        # (a type, its parent's name): parents are checked once all types are known
        self.subtypes_declared: list[tuple[ast.TypeDecl, ast.Name]] = []
        self.added_types: dict[str, str] = {}  # entities a novelty adds -> their type
        # entities declared with errors: already reported, so a use of one is not "unknown" again
        self.poisoned: set[str] = set()
        self.items = [(mod, it) for mod in modules for it in mod.items]
        self.main = modules[-1] if modules else ast.Module(main_file, ())
        self.header = self.main.header
        self.is_scenario = self.header is not None and self.header.kind == "scenario"
        self.world_items = [it for it in self.main.items] if self.is_scenario else []
        self.predicate_items = [it for _, it in self.items if isinstance(it, ast.PredicateDecl)]
        # what the world and novelty phases produce, in the Model's terms
        self.robot, self.table = m.Robot("panda"), m.Table()
        self.init: list[m.Fact | None] = []
        self.goal: tuple[m.Literal | None, ...] | None = None
        self.novelties: list[m.Novelty] = []
        self.jitter: list[m.Jitter | None] = []

    # ---- reporting -------------------------------------------------------
    def error(self, span: m.Span, message: str, expected: str | None = None, hint: str | None = None) -> None:
        self.diags.append(Diagnostic(span.file, span.line, span.col, message, expected, hint))

    def warn(self, span: m.Span, message: str, expected: str | None = None, hint: str | None = None) -> None:
        self.warnings.append(Diagnostic(span.file, span.line, span.col, message, expected, hint, "warning"))

    def unknown(self, kind: str, name: ast.Name, known, listed: bool = False) -> None:
        """`unknown KIND NAME`, with the closest known name; `listed`: the known names are a short
        fixed set of the language (shapes, skills), listed as what was expected."""
        if kind in ("entity", "object", "location") and name.value in self.poisoned:
            return
        expected = ", ".join(f"`{k}`" for k in sorted(known)) if listed and known else None
        self.error(name.span, f"unknown {kind} `{name.value}`", expected=expected, hint=did_you_mean(name.value, known))

    def declare(self, kind: str, name: ast.Name) -> bool:
        """Record a declaration; False (and an error) if the name is taken."""
        key = (kind, name.value)
        if not self.pddl_name(kind, name):
            return False
        if kind in ("entity", "object", "region") and name.value in RESERVED:
            self.error(name.span, f"`{name.value}` is a body of the world itself and cannot name {an(kind)}",
                       hint=f"call it something else, e.g. `{name.value}_1`")
            return False
        if key in self.first:
            f = self.first[key]
            self.error(name.span, f"duplicate {kind} `{name.value}`", hint=f"first declared at {f.file}:{f.line}:{f.col}")
            return False
        self.first[key] = name.span
        return True

    def pddl_name(self, kind: str, name: ast.Name) -> bool:
        """False (and an error) if `name` would reach PDDL as one of its keywords."""
        if kind not in PDDL_KINDS or name.value not in PDDL_KEYWORDS:
            return True
        shown = "location" if kind == "object" else kind
        if kind in ("entity", "object"):
            self.poisoned.add(name.value)  # reported here: a use of it is not "unknown" too
        self.error(name.span, f"`{name.value}` is a PDDL keyword and cannot name {an(shown)}",
                   hint=f"the compiled PDDL would not parse; rename it, e.g. `{name.value}_{shown}`")
        return False

    def arity(self, name: ast.Name, want: int, got: int, kind: str) -> None:
        self.error(name.span, f"{kind} `{name.value}` takes {want} argument{'s' if want != 1 else ''}, not {got}")

    def type_mismatch(self, arg: ast.Name, got: str, pred: str, want: str) -> None:
        self.error(arg.span, f"type mismatch: `{arg.value}` is {an(f'`{got}`')}, but `{pred}` expects {an(f'`{want}`')} here")

    # ---- the result ----------------------------------------------------------
    def model(self) -> m.Model:
        """The Model of what the phases built (only meaningful without diagnostics)."""
        header, is_scenario = self.header, self.is_scenario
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
            robot=self.robot,
            table=self.table,
            locations=tuple(self.locations.values()),
            regions=tuple(self.regions.values()),
            entities=tuple(self.entities.values()),
            problem=m.Problem(tuple(f for f in self.init if f), tuple(g for g in self.goal or () if g)),
            novelties=tuple(self.novelties),
            jitter=tuple(j for j in self.jitter if j),
            source=self.main_file,
        )


def an(word: str) -> str:
    """`word` with its indefinite article ("an angle", "a `lid`", "an `item`")."""
    return ("an " if word.lstrip("`")[:1] in tuple("aeiou") else "a ") + word
