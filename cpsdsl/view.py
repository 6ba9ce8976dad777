"""The live view of a run: the plan, each verdict, the AEP list, variants, what was learned,
and one line for the whole run (episode k/N, NOE, learned actions, simulated seconds against
the budget, wall time, an ETA).

On a terminal: colours, the run line and a bar per babbled AEP kept at the bottom.  Into a
file or a pipe: plain unwrapped lines, one per event, for logs and grep; the run line is
printed as each episode starts and when the run ends.  Silent with --json.
"""

from __future__ import annotations

import time

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TaskID, TextColumn

from . import events
from .cps.executor import margin_text


PIPED_WIDTH = 260  # a table written to a file or a pipe is laid out this wide, not at 80 columns


def output_console(stderr: bool = False) -> Console:
    """A rich Console: colours and the terminal's width on a terminal; into a file or a
    pipe, plain text whose lines are never wrapped (one event per line for logs and grep)."""
    c = Console(stderr=stderr, highlight=False)
    if c.is_terminal:
        return c
    return Console(stderr=stderr, highlight=False, soft_wrap=True, width=PIPED_WIDTH)


def duration(seconds: float) -> str:
    """`8.2 s`, `3m 05s`, `2h 01m`: wall time as a person reads it."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, s = divmod(int(round(seconds)), 60)
    return f"{minutes}m {s:02d}s" if minutes < 60 else f"{minutes // 60}h {minutes % 60:02d}m"


def run_line(p: dict, wall_s: float, eta: bool = True) -> str:
    """The whole run in one line, from a `progress` event's fields and the wall seconds so far.

    The ETA is when the first budget would be spent at the pace so far (episodes finished, or
    simulated seconds): an upper bound, since a solved run ends sooner; none before any pace is known."""
    spent = max(max(p["episode"] - 1, 0) / p["max_episodes"], p["sim_s"] / p["max_sim_s"])
    until = f" · ETA ≤ {duration(wall_s * (1 - spent) / spent)} (budget)" if eta and 0 < spent < 1 else ""
    return (f"episode {p['episode']}/{p['max_episodes']} · NOE {p['noe']} · learned {p['learned']} · "
            f"sim {p['sim_s']:.1f}/{p['max_sim_s']:g} s · wall {duration(wall_s)}{until}")


class LiveView:
    """The `on_event` callback of `cpsdsl run`: prints the run as it goes (see the module's doc)."""

    def __init__(self, console: Console | None = None):
        self.console = console or output_console(stderr=True)
        self.start = time.monotonic()
        self.progress: dict | None = None  # the latest `progress` event's fields
        self.bars: Progress | None = None  # on a terminal: the run line, and the AEP being babbled
        self.run_task: TaskID | None = None  # the run's bar
        self.aep_task: TaskID | None = None  # the bar of the AEP being babbled

    def __call__(self, e: events.Event) -> None:
        c = self.console
        if isinstance(e, events.Progress):
            self.progress = e.fields()
            self._show_run()
            return
        d = {k: [_escaped(x) for x in v] if isinstance(v, (list, tuple)) else _escaped(v) for k, v in e.fields().items()}
        if isinstance(e, events.Episode):
            self._end_aep()
            if not c.is_terminal and self.progress is not None:  # on a terminal, the bar at the bottom says it
                c.print(f"run: {run_line(self.progress, self._wall())}")
            forced = f"  [dim](trying {d['forced']})[/dim]" if d.get("forced") else ""
            if e.plan is not None:
                c.print(f"[bold]episode {d['episode']}[/bold] plan: " + " → ".join(d["plan"]) + forced)
        elif isinstance(e, events.Action):
            mark = "[green]ok[/green]" if e.ok else "[red]FAIL[/red]"
            why = ""
            if not e.ok:
                shown = [escape(margin_text(m)) for m in e.margins or ()] or d["missing"]
                why = "  missing " + ", ".join(shown) if shown else ""
                why += f"  ({d['message']})" if d.get("message") else ""
            c.print(f"  {e.index + 1}. {escape(e.step):<34} {mark}{why}")
        elif isinstance(e, events.Failure):
            c.print(f"  [red]episode {d['episode']} failed: a_f = {d['step']}[/red]")
        elif isinstance(e, events.Incubation):
            again = "resuming" if d["resumed"] else "new failure:"
            c.print(f"  [magenta]incubation {d['incubation']}, {again} {d['failure']}[/magenta]")
        elif isinstance(e, events.Resolved):
            c.print(f"  [green]incubation {d['incubation']} resolved: {d['failure']}[/green]")
        elif isinstance(e, events.Blame):
            verdict = "[yellow]blamed[/yellow]" if e.blamed else "not blamed"
            c.print(f"  {d['discovery']} (step {e.step + 1}) checked for this failure: {verdict} ({d['reason']})")
        elif isinstance(e, events.AEPList):
            shown = ", ".join(d["aeps"][:8]) + (" ..." if len(d["aeps"]) > 8 else "")
            c.print(f"  [cyan]{d['mode']} incubation (round {d['round']}):[/cyan] {len(d['aeps'])} AEPs  {shown}")
        elif isinstance(e, events.AEP):
            self._end_aep()
            c.print(f"  babbling {d['aep']} ({d['mode']}): {e.n} variants")
            bars = self._bars()
            if bars is not None:
                self.aep_task = bars.add_task("babbling", total=e.n, status=f"0/{e.n} variants")
        elif isinstance(e, events.Variant):
            if self.aep_task is not None and self.bars is not None:
                self.bars.advance(self.aep_task)
                task = self.bars.tasks[self.bars.task_ids.index(self.aep_task)]
                self.bars.update(self.aep_task, status=f"{task.completed:g}/{task.total:g} variants")
            verdict = "[green]accepted[/green]" if e.accepted else "[dim]rejected[/dim]"
            value = (" × ".join(f"{v:g}" for v in d["value"]) if isinstance(d["value"], list)
                     else d["value"] if isinstance(d["value"], str) else round(d["value"], 6))  # as the trace has it
            c.print(f"    variant {d['aep']} = {value}: {verdict}")
        elif isinstance(e, events.Learned):
            c.print(f"  [green]learned {d['action']}[/green] ({d['mode']})")
        elif isinstance(e, events.SearchEnd):
            c.print(f"  search {d['aep']} ended: {d['reason']}")
        elif isinstance(e, (events.Revised, events.Conditioned)):
            c.print(f"  [green]revised {d['action']}: now requires {d['precondition']}[/green]")

    def _wall(self) -> float:
        return time.monotonic() - self.start

    def _bars(self) -> Progress | None:
        """The bars at the bottom of a terminal, started on first use; None into a file or a pipe."""
        if self.bars is None and self.console.is_terminal:
            self.bars = Progress(BarColumn(bar_width=12), TextColumn("{task.description} {task.fields[status]}"),
                                 console=self.console, transient=True)
            self.bars.start()
        return self.bars

    def _show_run(self) -> None:
        bars, p = self._bars(), self.progress
        if bars is None or p is None:
            return
        if self.run_task is None:
            self.run_task = bars.add_task("[bold]run:[/bold]", total=p["max_episodes"], status="")
        bars.update(self.run_task, completed=p["episode"], status=run_line(p, self._wall()))

    def _end_aep(self) -> None:
        if self.aep_task is not None and self.bars is not None:
            self.bars.remove_task(self.aep_task)
            self.aep_task = None

    def stop(self) -> None:
        """Take the bars off the terminal (the run ended, or was interrupted)."""
        if self.bars is not None:
            self.bars.stop()
            self.bars = None

    def done(self, summary: dict, result: Console | None = None) -> None:
        """The last run line on the progress console; the result on `result` (stdout by default:
        what a script or a pipe keeps, while the progress goes to stderr)."""
        self.stop()
        if self.progress is not None:
            self.console.print(f"run: {run_line(self.progress, self._wall(), eta=False)}")
        c = result or output_console()
        if summary["solved"]:
            c.print(f"[bold green]solved[/bold green] after {summary['noe']} failed episode(s); "
                    f"TAC {summary['tac_sim_s']:.1f} sim s; success actions: {', '.join(summary['success_actions']) or '-'}")
        else:
            c.print(f"[bold red]not solved[/bold red]: {summary['end']}; learned: {', '.join(summary['learned_actions']) or '-'}")


def _escaped(v):
    """Text as rich shows it literally (a `[` is markup to rich); numbers as they are (a joint's value is a pair)."""
    return escape(v) if isinstance(v, str) else v
