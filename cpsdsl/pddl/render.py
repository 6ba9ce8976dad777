"""PDDL IR -> text, through jinja2 templates, canonically.

`render_domain` / `render_problem` print any IR (compiled, learned or read
back) with the one pair of templates, after sorting it into canonical order
(`ir.canonical_*`).  Same input, same bytes.  Printing needs no model and no
grounding: the readers and `diff` use it alone.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import jinja2

from . import ir

TEMPLATES = Path(__file__).with_name("templates")


@lru_cache(maxsize=1)
def _env() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["typed"] = ir.typed
    env.filters["sexpr"] = ir.sexpr
    env.filters["block"] = block
    env.filters["effect"] = effect
    env.filters["comment"] = comment
    return env


def comment(line: str) -> str:
    """One `;` comment line whatever the text (a file name, a provenance value read back):
    a line break in it would end the comment and let the rest be read as PDDL."""
    return " ".join(str(line).splitlines())


def block(f, indent: int) -> str:
    """A conjunction one conjunct per line; anything else on one line."""
    if isinstance(f, ir.And) and len(f.items) > 1:
        pad = " " * indent
        return "(and\n" + "\n".join(pad + ir.sexpr(i) for i in f.items) + ")"
    return ir.sexpr(f)


def effect(f, indent: int) -> str:
    """An action's effect as `block` prints it, but a lone cost `(increase (total-cost) 10)`
    inside `(and ...)`: Fast Downward's translator fails on a bare `increase` effect."""
    if f is None:
        return "(and)"
    return block(ir.And((f,)) if isinstance(f, ir.Increase) else f, indent)


def render_domain(d: ir.DomainIR) -> str:
    return _env().get_template("domain.pddl.j2").render(d=ir.canonical_domain(d))


def render_problem(p: ir.ProblemIR) -> str:
    return _env().get_template("problem.pddl.j2").render(p=ir.canonical_problem(p))
