"""HTML pages of a run directory and of a bench directory (`cpsdsl report`, `cpsdsl run --report`).

One self-contained file each, for a person rather than a script: inline CSS and
JS and no network, so it opens anywhere; a recorded run's videos stay files
under media/ (from `cpsdsl run --record`), linked relatively.  Everything shown
is read with the project's own readers (`rundir`, `pddl.diff`, `bench.report`);
the jinja2 templates in templates/ only lay it out, autoescaped, since scenario
text and names are user text.  The same directory gives the same page: no
clock, no absolute path.
"""

from __future__ import annotations

import base64
import hashlib
import os
import unicodedata
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import jinja2
import markupsafe

from . import __version__
from .cps.executor import margin_text
from .diagnostics import InputError
from .io import write_atomic
from .rundir.layout import DOMAIN, LEARNED_DOMAIN, MEDIA_INDEX, REPORT, SCENARIO
from .rundir.read import Clip, Event, RunDir, read_media, read_run

TEMPLATES = Path(__file__).with_name("templates")
RECORD_HINT = ("`cpsdsl run --record` records a run's episodes and variants as videos into media/ "
               "(`cpsdsl replay RUN_DIR` records a finished run)")


@lru_cache(maxsize=1)
def _env() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True, finalize=_isolated,
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["num"] = _num
    env.filters["margin"] = margin_text
    script = (TEMPLATES / "page.js").read_text(encoding="utf-8")
    env.globals.update(script=markupsafe.Markup(script), script_hash=_hash(script), version=__version__)
    return env


# Bidirectional classes that can reorder text around them: right-to-left letters and the controls.
_BIDI = {"R", "AL", "LRE", "RLE", "LRO", "RLO", "PDF", "LRI", "RLI", "FSI", "PDI"}
_OPENS = {"LRE": "\u202c", "RLE": "\u202c", "LRO": "\u202c", "RLO": "\u202c",
          "LRI": "\u2069", "RLI": "\u2069", "FSI": "\u2069"}  # an initiator -> what closes it


def _isolated(value: Any) -> Any:
    """Every `{{ value }}` of a page (jinja's finalize, before escaping): user text with right-to-left
    letters or bidi controls is set in an isolate (FSI ... PDI) with its own controls balanced, so a
    U+202E in a novelty's description turns at most that description around, never the page's
    sentence it stands in -- in element text and in attributes alike.  Pages' one rule for user
    text; terminals have theirs (`diagnostics.inert`)."""
    if not isinstance(value, str) or isinstance(value, markupsafe.Markup) or value.isascii():
        return value
    if not any(unicodedata.bidirectional(ch) in _BIDI for ch in value):
        return value
    out, open_ = [], []  # the closers of the embeddings and isolates open so far
    for ch in value:
        kind = unicodedata.bidirectional(ch)
        if kind in _OPENS:
            open_.append(_OPENS[kind])
        elif kind == "PDF":  # closes an embedding, not an isolate
            if not open_ or open_[-1] != "\u202c":
                continue
            open_.pop()
        elif kind == "PDI":  # closes its isolate and the embeddings inside it
            if "\u2069" not in open_:
                continue  # it would close the page's isolate instead
            while open_.pop() != "\u2069":
                pass
        out.append(ch)
    return "\u2068" + "".join(out) + "".join(reversed(open_)) + "\u2069"


def _hash(script: str) -> str:
    """The page script's hash for the page's Content-Security-Policy: that script runs, no other
    (a `<script>` that got past escaping still would not)."""
    return "sha256-" + base64.b64encode(hashlib.sha256(script.encode("utf-8")).digest()).decode()


def _num(v: Any, digits: int = 1) -> str:
    """A measure as the page prints it: seconds to `digits` decimals, whole numbers as they are."""
    if isinstance(v, bool) or v is None:
        return {True: "yes", False: "no", None: "-"}[v]
    if isinstance(v, float):
        return f"{v:,.{digits}f}"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, (list, tuple)):
        return ", ".join(map(str, v)) or "-"
    return str(v)


def _link(target: Path, page_dir: Path) -> str:
    """`target` as a link relative to the page's folder (pages and run directories move together)."""
    return Path(os.path.relpath(target.resolve(), page_dir.resolve())).as_posix()


# ---- a run ----------------------------------------------------------------------------------------

@dataclass
class Media:
    """A clip as the page shows it: links relative to the page, or why it cannot be shown."""

    clip: Clip
    src: str
    poster: str
    missing: str = ""  # the file the index names that is not there


@dataclass
class Episode:
    number: int
    plan: list[str] | None
    forced: str | None
    error: str | None
    steps: list[Event] = field(default_factory=list)
    unplannable: list[str] = field(default_factory=list)
    outcome: str = "failed"  # solved | failed | planner failed | unfinished
    a_f: str | None = None
    exec_sim_s: float = 0.0
    explore_sim_s: float = 0.0
    media: Media | None = None


@dataclass
class Variant:
    event: Event
    media: Media | None = None
    learned: list[Event] = field(default_factory=list)  # the action it became (and its look-ahead)
    look_ahead: list[Event] = field(default_factory=list)


@dataclass
class Babble:
    """One AEP babbled: its values, the variants run, the further values asked for."""

    event: Event
    variants: list[Variant] = field(default_factory=list)
    refine: list[Event] = field(default_factory=list)


@dataclass
class Incubation:
    number: int
    opened: Event  # its first `incubation` record
    returns: list[Event] = field(default_factory=list)  # the records of the failed episodes it came back in
    blocks: list[Event | Babble] = field(default_factory=list)  # aep_list records and babbled AEPs, in order
    resolved: Event | None = None
    revised: list[Event] = field(default_factory=list)


PAGE_SUFFIXES = (".html", ".htm")


def page_out(out: Path) -> Path:
    """`out`, where a page may be written: a new file or an HTML page, never over another file (a
    run's trace.jsonl, summary.json or PDDL, a bench's trials.jsonl, anything else a user made)."""
    target = Path(out).resolve()
    if target.exists() and (not target.is_file() or target.suffix.lower() not in PAGE_SUFFIXES):
        what = "a file that is not an HTML page" if target.is_file() else "not a regular file"
        raise InputError(f"{out}: {what}, and a page is never written over one (a run's trace.jsonl, "
                         f"summary.json, ...); give a new file's name, or an .html page's")
    return Path(out)


def write_run_page(run_dir: Path, out: Path | None = None) -> Path:
    """Write the page of the finished run at `run_dir` (default RUN_DIR/report.html); its path."""
    out = page_out(out if out is not None else Path(run_dir) / REPORT)
    run = read_run(run_dir)
    write_atomic(out, run_page(run, out.parent))
    return out


def run_page(run: RunDir, page_dir: Path) -> str:
    """The page of a run, its media linked relative to `page_dir` (where the page will be)."""
    from .pddl.diff import SIGN, compare_domains, origin

    episodes = _episodes(run)
    incubations = _incubations(run)
    try:
        clips = read_media(run.path)
    except InputError as e:  # the page still shows everything else, and says why there are no videos
        clips, warnings = (), [str(e).removeprefix(f"{run.path / MEDIA_INDEX}: ") + "; no videos shown"]
    else:
        warnings = _attach_media(run, clips, episodes, incubations, page_dir) if clips is not None else []
    in_pddl = {a.name for a in run.learned_domain.ir.actions}
    longest = max((ep.exec_sim_s + ep.explore_sim_s for ep in episodes), default=0.0) or 1.0
    return _env().get_template("run.html.j2").render(
        run=run, s=_public(run.summary), name=run.path.resolve().name, episodes=episodes, incubations=incubations,
        world=_world(run.summary),
        longest=longest, learned=run.of_type("learned"), in_pddl=in_pddl, revised=run.of_type("revised"),
        clips=clips, warnings=warnings, record_hint=RECORD_HINT, scenario=_scenario(run),
        domain_names=(DOMAIN, LEARNED_DOMAIN), sign=SIGN, origin=origin,
        diff=compare_domains(run.domain.ir, run.learned_domain.ir, DOMAIN, LEARNED_DOMAIN))


def _public(value):
    """`value` with every absolute path cut to its file name: a page is shared, and a path of the
    machine that made it says nothing to its reader (and more than it should about that machine)."""
    if isinstance(value, dict):
        return {k: _public(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_public(v) for v in value]
    if isinstance(value, str) and os.path.isabs(value):
        return Path(value).name
    return value


def _world(summary: dict) -> str:
    """The sentence that names the world every figure of the run comes from."""
    w = summary.get("world")
    if not isinstance(w, dict):  # a run from before summary.json named its world
        return f"the {summary.get('backend', 'pybullet')} backend"
    if w.get("backend") == "symbolic":
        return (f"the symbolic backend ({w.get('engine')}; rules {Path(str(w.get('rules_file'))).name}, "
                f"sha256 {str(w.get('rules_sha256'))[:12]}): outcomes declared, not physics")
    return f"the {w.get('backend')} backend ({w.get('engine')})"


def _episodes(run: RunDir) -> list[Episode]:
    """The episodes in order, each with its steps, its outcome and its simulated seconds."""
    episodes: dict[int, Episode] = {}
    pending_unplannable: dict[int, list[str]] = {}
    for e in run.events:
        n = e.episode
        if n is None:  # the records of no episode (`end`)
            continue
        if e.type == "episode":
            episodes[n] = Episode(n, e.plan, e.get("forced"), e.get("error"), unplannable=pending_unplannable.pop(n, []))
        elif e.type == "unplannable":  # precedes the episode record of the plan it was left out of
            pending_unplannable.setdefault(n, []).append(e.action)
        elif e.type == "action" and n in episodes:
            episodes[n].steps.append(e)
            episodes[n].exec_sim_s += e.sim_s
        elif e.type == "variant" and n in episodes:
            episodes[n].explore_sim_s += e.sim_s
    ordered = [episodes[n] for n in sorted(episodes)]
    if ordered and ordered[-1].plan is None:
        ordered[-1].outcome = "planner failed"
    elif ordered and run.summary.get("solved"):
        ordered[-1].outcome = "solved"
    failed = [ep for ep in ordered if ep.outcome == "failed"]
    failures = list(run.summary.get("failures", []))  # a_f of each failed episode, in order
    if len(failed) > len(failures):  # the last one never ended (Ctrl-C mid-plan)
        failed.pop().outcome = "unfinished"
    for ep, a_f in zip(failed, failures):
        ep.a_f = a_f
    return ordered


def _incubations(run: RunDir) -> list[Incubation]:
    """Each incubation with what it babbled, in trace order: AEP lists, AEPs with their variants
    (and what each accepted one became), its resolution and the preconditions it taught."""
    found: dict[int, Incubation] = {}
    babbling: dict[int, Babble] = {}
    for e in run.events:
        n = e.get("incubation")
        if n is None:
            continue
        if e.type == "incubation":
            if n in found:
                found[n].returns.append(e)
            else:
                found[n] = Incubation(n, e)
            continue
        inc = found.get(n)
        if inc is None:  # a record of an incubation the trace never opened: not ours to invent
            continue
        if e.type == "aep_list":
            inc.blocks.append(e)
        elif e.type == "aep":
            babbling[n] = Babble(e)
            inc.blocks.append(babbling[n])
        elif e.type == "refine" and n in babbling:
            babbling[n].refine.append(e)
        elif e.type == "variant" and n in babbling:
            babbling[n].variants.append(Variant(e))
        elif e.type == "learned" and n in babbling and babbling[n].variants:
            babbling[n].variants[-1].learned.append(e)  # written right after the variant it came from
        elif e.type == "look_ahead" and n in babbling and babbling[n].variants:
            babbling[n].variants[-1].look_ahead.append(e)
        elif e.type == "resolved":
            inc.resolved = e
        elif e.type == "revised":
            inc.revised.append(e)
    return [found[n] for n in sorted(found)]


def _attach_media(run: RunDir, clips: tuple[Clip, ...], episodes: list[Episode], incubations: list[Incubation],
                  page_dir: Path) -> list[str]:
    """Give each episode its clip and each variant its own, in the order the run recorded them
    (a variant's clips are matched to the trace's variants of its episode one by one, and must
    agree on the verdict); what does not match is left out, and said."""
    warnings = []
    by_number = {ep.number: ep for ep in episodes}
    variants: dict[int, list[Variant]] = {}
    for inc in incubations:
        for block in inc.blocks:
            for v in getattr(block, "variants", ()):
                variants.setdefault(v.event.episode, []).append(v)
    for v_list in variants.values():
        v_list.sort(key=lambda v: v.event.line)
    taken: dict[int, int] = {}
    for clip in clips:
        media = _media(run, clip, page_dir)
        if clip.kind == "episode":
            ep = by_number.get(clip.episode)
            if ep is None:
                warnings.append(f"{clip.file}: a clip of episode {clip.episode}, which the trace does not have; "
                                f"left out")
            elif ep.media is None:
                ep.media = media
            continue
        k = taken.get(clip.episode, 0)
        taken[clip.episode] = k + 1
        mine = variants.get(clip.episode, [])
        if k >= len(mine):
            warnings.append(f"{clip.file}: episode {clip.episode} has {len(mine)} variants in the trace, "
                            f"this clip would be number {k + 1}; left out")
        elif clip.verdict is not None and clip.verdict != mine[k].event.verdict:
            warnings.append(f"{clip.file}: {clip.verdict}, but variant {k + 1} of episode {clip.episode} "
                            f"was {mine[k].event.verdict} in the trace; left out")
        else:
            mine[k].media = media
    return warnings


def _media(run: RunDir, clip: Clip, page_dir: Path) -> Media:
    missing = next((f for f in (clip.file, clip.poster) if not (run.path / f).is_file()), "")
    return Media(clip, _link(run.path / clip.file, page_dir), _link(run.path / clip.poster, page_dir), missing)


@dataclass
class Scenario:
    """The scenario as the run read it, and where in it the run's novelty is declared."""

    lines: list[str]
    novelty_lines: range  # line numbers, from 1; empty when it is not found (or the original world)
    description: str | None


def _scenario(run: RunDir) -> Scenario | None:
    """scenario.cps with its novelty's lines, found by the language's own parser; None without the file."""
    if run.scenario is None:
        return None
    from .lang import ast
    from .lang.parse import parse_text, split_items

    lines = run.scenario.splitlines()
    novelty = run.summary.get("novelty")
    module, _ = parse_text(run.scenario, SCENARIO)  # a file that ran parses; a damaged one shows as text
    decl = next((it for it in module.items if isinstance(it, ast.NoveltyDecl) and it.name.value == novelty), None)
    if decl is None:
        return Scenario(lines, range(0), None)
    at = decl.name.span.line
    start, text = next((n, t) for n, t in reversed(split_items(run.scenario)) if n <= at)
    end = start + len(text.rstrip().splitlines())
    return Scenario(lines, range(start, end), decl.description)


# ---- a bench ---------------------------------------------------------------------------------------

TRIAL_COLUMNS = (("scenario", "scenario"), ("strategy", "strategy"), ("delta", "Δn"), ("trial", "trial"),
                 ("seed", "seed"), ("status", "status"), ("solved", "solved"), ("noe", "NOE"),
                 ("episodes", "episodes"), ("tac_sim_s", "TAC s"), ("explore_sim_s", "babbling s"),
                 ("variant_executions", "variants"), ("learned", "learned"), ("learned_emitted", "in PDDL"),
                 ("success_actions", "success actions"), ("wall_s", "wall s"), ("end", "end"))


@dataclass(frozen=True)
class BenchTable:
    """What a bench page shows, as `bench.report` computes it (the page renders, it computes nothing):
    Table IV's title, columns and each group's cells, the summary, the world sentence, and each
    trial as (its run's name, its run directory, its row), in the order shown."""

    title: str
    columns: tuple[str, ...]
    text_columns: tuple[str, ...]
    groups: list[tuple[dict, tuple[str, ...]]]
    summary: dict
    world_note: str
    trials: list[tuple[str, Path, dict]]


def write_bench_page(bench_dir: Path, table: BenchTable, figures: tuple[str, str], out: Path | None = None) -> Path:
    """Write the page of a bench (default DIR/report.html): Table IV beside the paper's, Figures 2
    and 3 (`figures`: their SVG text, embedded), every trial's row, sortable, linked to its run."""
    out = page_out(out if out is not None else Path(bench_dir) / REPORT)
    trials = []
    for name, run_dir, row in table.trials:
        page = run_dir / REPORT
        link = _link(page, out.parent) if page.is_file() else _link(run_dir, out.parent) + "/" if run_dir.is_dir() \
            else None
        trials.append((name, link, row))
    html = _env().get_template("bench.html.j2").render(
        name=Path(bench_dir).resolve().name, title=table.title, columns=table.columns,
        text_columns=table.text_columns, groups=table.groups, summary=table.summary, trials=trials,
        trial_columns=TRIAL_COLUMNS, figures=[_svg_uri(f) for f in figures], world_note=table.world_note)
    write_atomic(out, html)
    return out


def _svg_uri(svg: str) -> str:
    """An SVG as an image's data: URI (each figure keeps its own ids, apart from the page's)."""
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode("utf-8")).decode("ascii")
