"""Tables, plots and the HTML page (`pages`) of a benchmark, from its rows alone (DIR/trials.jsonl).

Per scenario and Δn: trials, success rate, aNOE and aTAC with 95% bootstrap
confidence intervals, median and IQR, next to the paper's numbers (Table IV
and the Δn sweep of Figure 2); the success-action frequencies of Figure 3.
NOE and TAC are measured on solved trials only: the paper's measures count
the episodes and cost *until success*, which an unsolved trial (budget spent,
timeout, crash) does not have; it counts against the success rate instead.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from ..io import write_atomic
from ..diagnostics import InputError
from .rows import SETTINGS, latest_rows, load_rows, read_settings, row_key, warn

BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 0  # the report is a pure function of the rows
CI_LEVEL = 0.95

# The paper's published numbers, as re-aggregated from the authors' per-trial logs in
# /work/shared/reference/ORIGINAL.md ("Results to reproduce"; the paper's Table IV and Figure 2).
# scenario -> (experiment, trials, aNOE, aTAC sim s).  Experiment 3 had 11 logged trials (the paper says 10).
PAPER_TABLE_IV = {
    "heavy_cover": (1, 60, 1.23, 83.09),
    "light_cover": (2, 60, 3.32, 578.63),
    "burner": (3, 11, 13.90, 2098.71),
}
# (scenario, Δn) -> (trials, aNOE, aTAC sim s): the Δn sweep, 20 trials each.
PAPER_DELTA_SWEEP = {
    ("heavy_cover", 3): (20, 1.15, 65.0), ("heavy_cover", 5): (20, 1.40, 93.0), ("heavy_cover", 7): (20, 1.15, 91.0),
    ("light_cover", 3): (20, 3.05, 429.0), ("light_cover", 5): (20, 3.50, 603.0), ("light_cover", 7): (20, 3.40, 704.0),
}
FIGURE_2 = "figure2_noe_tac_by_delta.png"
FIGURE_3 = "figure3_success_actions.png"
FIGURE_FORMATS = ("png", "pdf", "svg")  # PNG for a look, PDF and SVG for a paper
_UNDATED = {"pdf": {"CreationDate": None}, "svg": {"Date": None}}  # the same rows, the same bytes


# ---- statistics -------------------------------------------------------------------------------------

def bootstrap_ci(values, resamples: int = BOOTSTRAP_RESAMPLES, level: float = CI_LEVEL,
                 seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean, from a fixed seed."""
    v = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, len(v), size=(resamples, len(v)))].mean(axis=1)
    lo, hi = np.percentile(means, [50 * (1 - level), 50 * (1 + level)])
    return float(lo), float(hi)


def describe(values) -> dict:
    """n, mean with its bootstrap CI, median and quartiles; None measures when there are no values."""
    v = np.asarray(values, dtype=float)
    if not len(v):
        return {"n": 0, "mean": None, "ci": None, "median": None, "q25": None, "q75": None}
    q25, median, q75 = np.percentile(v, [25, 50, 75])
    return {"n": len(v), "mean": float(v.mean()), "ci": list(bootstrap_ci(v)), "median": float(median),
            "q25": float(q25), "q75": float(q75)}


def paper_numbers(scenario: str, delta: int) -> dict | None:
    """Table IV at Δn = 3 (the paper's setting), else the Δn sweep; None where the paper has none."""
    if delta == 3 and scenario in PAPER_TABLE_IV:
        _, trials, noe, tac = PAPER_TABLE_IV[scenario]
    elif (scenario, delta) in PAPER_DELTA_SWEEP:
        trials, noe, tac = PAPER_DELTA_SWEEP[scenario, delta]
    else:
        return None
    return {"trials": trials, "noe": noe, "tac_sim_s": tac}


def scenario_order(scenario: str) -> tuple:
    """Experiments 1, 2, 3 first, in the paper's order; other scenarios after them by name."""
    return (PAPER_TABLE_IV.get(scenario, (99,))[0], scenario)


def summarize(rows: list[dict]) -> dict:
    """The summary of a benchmark: one group per (scenario, strategy, Δn)."""
    keys = sorted({(r["scenario"], r["strategy"], r["delta"]) for r in rows},
                  key=lambda k: (scenario_order(k[0]), k[1], k[2]))
    groups = []
    for scenario, strategy, delta in keys:
        g = [r for r in rows if (r["scenario"], r["strategy"], r["delta"]) == (scenario, strategy, delta)]
        solved = [r for r in g if r["status"] == "ok" and r["solved"]]
        status = Counter(r["status"] for r in g)
        groups.append({
            "scenario": scenario,
            "experiment": PAPER_TABLE_IV.get(scenario, (None,))[0],
            "novelty": g[0]["novelty"],
            "strategy": strategy,
            "delta": delta,
            "trials": len(g),
            "finished": status["ok"],
            "timeouts": status["timeout"],
            "crashed": status["crashed"],
            "solved": len(solved),
            "success_rate": len(solved) / len(g),
            "noe": describe([r["noe"] for r in solved]),
            "tac_sim_s": describe([r["tac_sim_s"] for r in solved]),
            "wall_s": describe([r["wall_s"] for r in g if r["status"] == "ok"]),
            "success_actions": dict(sorted(Counter(a for r in solved for a in r["success_actions"]).items())),
            "learned": describe([r["learned"] for r in solved if r.get("learned") is not None]),
            "learned_emitted": describe([r["learned_emitted"] for r in solved if r.get("learned_emitted") is not None]),
            "paper": paper_numbers(scenario, delta),
        })
    return {"measured_on": "solved trials (NOE, TAC); finished trials (wall_s)",
            "bootstrap": {"resamples": BOOTSTRAP_RESAMPLES, "seed": BOOTSTRAP_SEED, "level": CI_LEVEL},
            "groups": groups}


# ---- rendering ----------------------------------------------------------------------------------------

def report(out_dir: Path, console=None, formats: tuple[str, ...] = ("png",), html: Path | None = None) -> dict:
    """Print the table, write DIR/summary.json, the two figures (in each of `formats`) and the
    HTML page (`html`, default DIR/report.html), from DIR/trials.jsonl alone."""
    from ..pages import write_bench_page

    rows = latest_rows(load_rows(out_dir, warn=warn), warn)
    if not rows:
        raise InputError(f"{out_dir}: no trials (no rows in trials.jsonl)")
    summary = {**summarize(rows), "world": bench_world(Path(out_dir))}
    write_atomic(Path(out_dir) / "summary.json", json.dumps(summary, indent=2) + "\n")
    page = write_bench_page(Path(out_dir), bench_table(Path(out_dir), rows, summary),
                            figures(rows, Path(out_dir), formats), html)
    if console is None:
        from ..view import output_console

        console = output_console()
    console.print(table(summary, console.width))
    console.print(world_note(summary["world"]), highlight=False)
    shown = ", ".join(Path(f).stem + "." + "/".join(formats) for f in (FIGURE_2, FIGURE_3))
    console.print(f"rows: {Path(out_dir) / 'trials.jsonl'}; summary.json, {shown} in {out_dir}; page: {page}",
                  highlight=False)
    return summary


def bench_table(out_dir: Path, rows: list[dict], summary: dict):
    """The page's data (pages.BenchTable): Table IV as the console prints it, and each trial with
    its run directory, in the table's order."""
    from ..pages import BenchTable
    from .trials import run_name

    ordered = sorted(rows, key=lambda r: (scenario_order(r["scenario"]), r["strategy"], r["delta"], r["trial"]))
    trials = [(run_name(*row_key(r)), out_dir / "runs" / run_name(*row_key(r)), r) for r in ordered]
    return BenchTable(TABLE_TITLE, TABLE_COLUMNS, TEXT_COLUMNS, [(g, table_cells(g)) for g in summary["groups"]],
                      summary, world_note(summary["world"]), trials)


def _mean_ci(d: dict, fmt: str) -> str:
    if d["mean"] is None:
        return "-"
    return f"{d['mean']:{fmt}} [{d['ci'][0]:{fmt}}, {d['ci'][1]:{fmt}}]"


def _median_iqr(d: dict, fmt: str) -> str:
    if d["median"] is None:
        return "-"
    return f"{d['median']:{fmt}} ({d['q25']:{fmt}}–{d['q75']:{fmt}})"


TABLE_TITLE = "Table IV: ours (solved trials; mean [95% bootstrap CI], median (IQR)) vs the paper"
TABLE_COLUMNS = ("Exp", "scenario", "strategy", "Δn", "trials (paper)", "solved", "aNOE [95% CI]", "NOE med (IQR)",
                 "paper aNOE", "aTAC s [95% CI]", "TAC med (IQR)", "paper aTAC", "learned M / PDDL")
TEXT_COLUMNS = ("scenario", "strategy")  # left-aligned; the others are numbers


PAPER_WORLD = "a Baxter robot in a 3D physics simulation (the paper, §IV)"


def bench_world(out_dir: Path) -> dict:
    """The world every trial of the bench ran in, from DIR/bench.json (a bench from before it
    existed ran in PyBullet): its backend and, for the symbolic one, its rules file's name."""
    settings = read_settings(out_dir) or {"world": "pybullet", "rules": None}
    if not isinstance(settings.get("world"), str):
        raise InputError(f"{out_dir / SETTINGS}: not a bench settings file (no `world`)")
    rules = settings.get("rules")
    return {"backend": settings["world"], "rules_file": Path(rules).name if isinstance(rules, str) else None,
            "physics": settings["world"] != "symbolic"}


def world_note(world: dict) -> str:
    """The sentence that says which world the measured columns come from, and how the paper's compare."""
    if not world["physics"]:
        return (f"World: the symbolic backend (rules {world['rules_file']}): outcomes declared, not physics. "
                f"Its NOE and TAC are NOT comparable with the paper's columns, measured on {PAPER_WORLD}.")
    return f"World: the {world['backend']} backend (contact physics); the paper's columns: {PAPER_WORLD}."


def table_cells(g: dict) -> tuple[str, ...]:
    """One group's row of Table IV, as text (the console's table and the HTML page print the same)."""
    p = g["paper"]
    trouble = ", ".join(f"{g[k]} {k}" for k in ("timeouts", "crashed") if g[k])
    return (str(g["experiment"] or "-"), g["scenario"], g["strategy"], str(g["delta"]),
            f"{g['trials']} ({p['trials'] if p else '-'})",
            f"{g['success_rate']:.0%}" + (f" ({trouble})" if trouble else ""),
            _mean_ci(g["noe"], ".2f"), _median_iqr(g["noe"], "g"), f"{p['noe']:.2f}" if p else "-",
            _mean_ci(g["tac_sim_s"], ".1f"), _median_iqr(g["tac_sim_s"], ".0f"),
            f"{p['tac_sim_s']:.1f}" if p else "-", _learned(g))


COMPACT_COLUMNS = ("Exp", "scenario", "strategy", "Δn", "solved", "aNOE", "paper", "aTAC s", "paper")


def compact_cells(g: dict) -> tuple[str, ...]:
    """One group's row for a terminal too narrow for Table IV: the means beside the paper's, no intervals."""
    full = dict(zip(TABLE_COLUMNS, table_cells(g)))
    return (full["Exp"], g["scenario"], g["strategy"], full["Δn"], full["solved"], _mean(g["noe"], ".2f"),
            full["paper aNOE"], _mean(g["tac_sim_s"], ".1f"), full["paper aTAC"])


def _mean(d: dict, fmt: str) -> str:
    return "-" if d["mean"] is None else f"{d['mean']:{fmt}}"


def table(summary: dict, width: int | None = None):
    """The paper's Table IV (Exp, trials, aNOE, aTAC), per Δn, with ours beside the paper's; on a
    console narrower than that (`width`), the means only (the page and summary.json have it all)."""
    from rich.console import Console
    from rich.table import Table

    def build(title: str, columns: tuple[str, ...], cells) -> Table:
        t = Table(title=title, title_justify="left")
        for name in columns:
            t.add_column(name, justify="left" if name in TEXT_COLUMNS else "right", no_wrap=True)
        for g in summary["groups"]:
            t.add_row(*cells(g))
        return t

    full = build(TABLE_TITLE, TABLE_COLUMNS, table_cells)
    if width is None or Console(width=10_000).measure(full).maximum <= width:
        return full
    return build("Table IV, compact (the terminal is narrow; `cpsdsl report DIR` writes the whole table as a page): "
                 "ours, mean of solved trials, vs the paper", COMPACT_COLUMNS, compact_cells)


def _learned(g: dict) -> str:
    """Mean accepted variants per trial, and how many of them domain.learned.pddl carries."""
    m, e = g.get("learned", {}).get("mean"), g.get("learned_emitted", {}).get("mean")
    return "-" if m is None else f"{m:.1f} / {'-' if e is None else f'{e:.1f}'}"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only, never a window (and no display needed)
    matplotlib.rcParams["svg.hashsalt"] = "cpsdsl"  # SVG element ids from a fixed salt, not a random one
    import matplotlib.pyplot as plt

    return plt


def _scenarios(rows: list[dict]) -> list[str]:
    return sorted({r["scenario"] for r in rows}, key=scenario_order)


def figures(rows: list[dict], out_dir: Path, formats: tuple[str, ...]) -> tuple[str, str]:
    """Figures 2 and 3, each drawn once: written into `out_dir` in each of `formats`, and
    returned as SVG text for the HTML page (undated: the same rows, the same bytes)."""
    import io

    plt = _pyplot()
    shown = []
    for draw, name in ((figure_delta, FIGURE_2), (figure_success_actions, FIGURE_3)):
        fig = draw(rows)
        for f in formats:  # drawn in memory, then renamed into place: a killed report leaves no half figure
            data = io.BytesIO()
            fig.savefig(data, format=f, dpi=110, metadata=_UNDATED.get(f))
            write_atomic((Path(out_dir) / name).with_suffix("." + f), data.getvalue())
        buf = io.StringIO()
        fig.savefig(buf, format="svg", metadata=_UNDATED["svg"])
        plt.close(fig)
        shown.append(buf.getvalue())
    return shown[0], shown[1]


def figure_delta(rows: list[dict]):
    """Figure 2: NOE and TAC of solved trials per Δn (and strategy, when there are several),
    box plots per scenario (the paper's sweep means as ×)."""
    plt = _pyplot()
    scenarios = _scenarios(rows)
    several = len({r["strategy"] for r in rows}) > 1
    fig, axes = plt.subplots(len(scenarios), 2, figsize=(9, 3.2 * len(scenarios)), squeeze=False)
    for (ax_noe, ax_tac), scenario in zip(axes, scenarios):
        cells = sorted({(r["strategy"], r["delta"]) for r in rows if r["scenario"] == scenario})
        for ax, key, label in ((ax_noe, "noe", "NOE (failed episodes)"), (ax_tac, "tac_sim_s", "TAC (sim s)")):
            data = [[r[key] for r in rows if (r["scenario"], r["strategy"], r["delta"]) == (scenario, *cell)
                     and r["status"] == "ok" and r["solved"]] for cell in cells]
            shown = [i for i, v in enumerate(data) if v]
            if shown:
                ax.boxplot([data[i] for i in shown], positions=shown, showmeans=True)
            paper = [(i, paper_numbers(scenario, d)) for i, (_, d) in enumerate(cells)]
            paper = [(i, p[key]) for i, p in paper if p]
            if paper:
                ax.plot(*zip(*paper), "rx", markersize=9, label="paper mean")
                ax.legend(loc="best", fontsize="small")
            ax.set_xticks(range(len(cells)), [f"{st} Δn={d}" if several else f"Δn={d}" for st, d in cells])
            ax.set_xlim(-0.5, len(cells) - 0.5)
            ax.set_ylabel(label)
            ax.set_title(f"{scenario}" + ("" if shown else " (no solved trials)"))
    fig.tight_layout()
    return fig


def figure_success_actions(rows: list[dict]):
    """Figure 3: how often each learned action was part of the successful plan, per scenario, stacked by Δn."""
    plt = _pyplot()
    scenarios = _scenarios(rows)
    counts = {s: Counter((a, r["delta"]) for r in rows if r["scenario"] == s and r["status"] == "ok" and r["solved"]
                         for a in r["success_actions"]) for s in scenarios}
    heights = [max(1, len({a for a, _ in counts[s]})) for s in scenarios]
    fig, axes = plt.subplots(len(scenarios), 1, figsize=(8, 1.2 + 0.35 * sum(heights) + 0.8 * len(scenarios)),
                             squeeze=False, gridspec_kw={"height_ratios": heights})
    for (ax,), scenario in zip(axes, scenarios):
        c = counts[scenario]
        actions = sorted({a for a, _ in c}, key=lambda a: (-sum(n for (b, _), n in c.items() if b == a), a))
        left = np.zeros(len(actions))
        for d in sorted({d for _, d in c}):
            n = np.array([c[a, d] for a in actions], dtype=float)
            ax.barh(range(len(actions)), n, left=left, label=f"Δn={d}")
            left += n
        ax.set_yticks(range(len(actions)), actions)
        ax.invert_yaxis()
        ax.set_xlabel("solved trials using it")
        ax.set_title(scenario + ("" if actions else " (no solved trials)"))
        if actions:
            ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")
    fig.tight_layout()
    return fig
