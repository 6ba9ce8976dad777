"""The live view of a run: the plan, each verdict, the AEP list, variants, what was learned.

Rich colours on a terminal, plain lines when piped; silent with --json.
"""

from __future__ import annotations

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn


PIPED_WIDTH = 260  # a table written to a file or a pipe is laid out this wide, not at 80 columns


def output_console(stderr: bool = False) -> Console:
    """A rich Console: colours and the terminal's width on a terminal; into a file or a
    pipe, plain text whose lines are never wrapped (one event per line for logs and grep)."""
    c = Console(stderr=stderr, highlight=False)
    if c.is_terminal:
        return c
    return Console(stderr=stderr, highlight=False, soft_wrap=True, width=PIPED_WIDTH)


class LiveView:
    def __init__(self, console: Console | None = None):
        self.console = console or output_console(stderr=True)
        self.progress: Progress | None = None
        self.task = None

    def __call__(self, event: str, **d) -> None:
        c = self.console
        d = {k: escape(v) if isinstance(v, str) else [escape(x) for x in v] if isinstance(v, (list, tuple)) else v
             for k, v in d.items()}
        if event == "plan":
            forced = f"  [dim](trying {d['forced']})[/dim]" if d.get("forced") else ""
            c.print(f"[bold]episode {d['episode']}[/bold] plan: " + " → ".join(d["steps"]) + forced)
        elif event == "action":
            mark = "[green]ok[/green]" if d["ok"] else "[red]FAIL[/red]"
            why = ""
            if not d["ok"]:
                why = "  missing " + ", ".join(d["missing"]) if d["missing"] else ""
                why += f"  ({d['message']})" if d.get("message") else ""
            c.print(f"  {d['index'] + 1}. {d['step']:<34} {mark}{why}")
        elif event == "failure":
            c.print(f"  [red]a_f = {d['step']}[/red]")
        elif event == "incubation":
            again = "resuming" if d["resumed"] else "new failure:"
            c.print(f"  [magenta]incubation {d['incubation']}, {again} {d['failure']}[/magenta]")
        elif event == "resolved":
            c.print(f"  [green]incubation {d['incubation']} resolved: {d['failure']}[/green]")
        elif event == "aeps":
            shown = ", ".join(d["aeps"][:8]) + (" ..." if len(d["aeps"]) > 8 else "")
            c.print(f"  [cyan]{d['mode']} incubation (round {d['round']}):[/cyan] {len(d['aeps'])} AEPs  {shown}")
        elif event == "aep":
            self._close()
            c.print(f"  babbling {d['aep']} ({d['mode']}): {d['n']} variants")
            if c.is_terminal:
                self.progress = Progress(TextColumn("    "), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                                         console=c, transient=True)
                self.progress.start()
                self.task = self.progress.add_task("variants", total=d["n"])
        elif event == "variant":
            if self.progress is not None:
                self.progress.advance(self.task)
            verdict = "[green]accepted[/green]" if d["accepted"] else "[dim]rejected[/dim]"
            c.print(f"    {d['param']} = {d['value']:<10} {verdict}" if not isinstance(d["value"], str)
                    else f"    {d['param']} = {d['value']} {verdict}")
        elif event == "learned":
            c.print(f"  [green]learned {d['action']}[/green] ({d['mode']})")
        elif event == "revised":
            c.print(f"  [green]revised {d['action']}: now requires {d['precondition']}[/green]")

    def _close(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None

    def done(self, summary: dict) -> None:
        self._close()
        c = self.console
        if summary["solved"]:
            c.print(f"[bold green]solved[/bold green] after {summary['noe']} failed episode(s); "
                    f"TAC {summary['tac_sim_s']:.1f} sim s; success actions: {', '.join(summary['success_actions']) or '-'}")
        else:
            c.print(f"[bold red]not solved[/bold red]: {summary['end']}; learned: {', '.join(summary['learned_actions']) or '-'}")
