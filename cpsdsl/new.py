"""`cpsdsl new NAME`: a scenario skeleton to start from, that checks clean and runs.

One template per shipped domain (templates/new/DOMAIN.cps.j2), with comments
that teach the language, and the symbolic rules that decide its novelty
(templates/new/DOMAIN.rules.yaml.j2), so the first run takes seconds.  Every
skeleton is checked by the language's own checker before it is written (a
template that does not check is a bug of cpsdsl), and nothing a user has is
overwritten.
"""

from __future__ import annotations

import re
from pathlib import Path

from .diagnostics import InputError
from .io import write_atomic

TEMPLATES = Path(__file__).with_name("templates") / "new"
DOMAINS = tuple(sorted(p.name.removesuffix(".cps.j2") for p in TEMPLATES.glob("*.cps.j2")))
NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")  # the grammar's NAME, as a scenario name must be


def new_scenario(name: str, domain: str = "kitchen", out_dir: str | Path = ".") -> tuple[Path, Path]:
    """Write NAME.cps and NAME.rules.yaml into `out_dir` (created if missing); InputError for a
    name the language cannot take, an unknown domain, or a file that is already there."""
    import jinja2

    from .lang.check import analyse

    if not NAME.match(name):
        raise InputError(f"`{name}` cannot name a scenario: a letter or _ first, then letters, digits or _ "
                         f"(e.g. {re.sub(r'[^A-Za-z0-9_]', '_', name).lstrip('0123456789') or 'my_scenario'})")
    if domain not in DOMAINS:
        raise InputError(f"no scenario template for domain `{domain}` (templates: {', '.join(DOMAINS)})")
    out = Path(out_dir)
    files = (out / f"{name}.cps", out / f"{name}.rules.yaml")
    taken = [str(f) for f in files if f.exists()]
    if taken:
        raise InputError(f"{', '.join(taken)}: already there; `cpsdsl new` overwrites nothing (choose another name)")
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True, autoescape=False)
    scenario = env.get_template(f"{domain}.cps.j2").render(name=name)
    rules = env.get_template(f"{domain}.rules.yaml.j2").render(name=name)
    model, report = analyse(str(files[0]), text=scenario)
    if model is None or report.diagnostics:  # a template that does not check clean is cpsdsl's bug, not the user's
        raise RuntimeError(f"the {domain} scenario template does not check clean:\n{report.render()}")
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(files[0], scenario)
    write_atomic(files[1], rules)
    return files
