"""One row per scenario and strategy of a `cpsdsl bench` directory, with what the motion search did.

    cpsdsl bench scenarios/sideways_lever.cps ... --strategy paper,informed-no-motion,informed --out DIR
    python bench/motion_table.py DIR

Reads DIR/trials.jsonl and each trial's trace (DIR/runs/*/trace.jsonl): solved fraction, NOE,
variant executions, the motion rollouts of the search that met the missing effects (median and
range over the solved trials that searched), the simulated seconds all motion rollouts took,
TAC, wall seconds, and how the first trial's last search ended.  Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path


def searches(trace: Path) -> tuple[list[dict], float]:
    """The trial's search_end records, and the simulated seconds of its motion rollouts."""
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    ends = [r for r in records if r["type"] == "search_end"]
    rollouts = {r["aep"] for r in ends}
    sim = sum(r.get("sim_s", 0.0) for r in records if r["type"] == "variant" and r["aep"] in rollouts)
    return ends, sim


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("bench")
    a = ap.parse_args()
    root = Path(a.bench)
    rows = [json.loads(line) for line in (root / "trials.jsonl").read_text().splitlines()]
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["scenario"], r["strategy"]), []).append(r)
    print("| scenario | strategy | solved | NOE (mean) | variant executions (mean) | motion rollouts to success "
          "(median, range) | motion sim s (mean) | TAC sim s (mean) | wall s (mean) | how trial 0's last search ended |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (scenario, strategy), trials in sorted(groups.items()):
        found, sims, first = [], [], "no search"
        for t in sorted(trials, key=lambda t: t["trial"]):
            ends, sim = searches(root / "runs" / f"{scenario}-{strategy}-d{t['delta']}-t{t['trial']}" / "trace.jsonl")
            sims.append(sim)
            met = [e["tried"] for e in ends if e["reason"].startswith("a motion met")]
            if t["solved"] and met:
                found.append(met[-1])
            if t["trial"] == 0 and ends:
                first = ends[-1]["reason"]
        mean = lambda k: statistics.mean(t[k] for t in trials)  # noqa: E731
        to_success = f"{statistics.median(found):g} ({min(found)}–{max(found)})" if found else "—"
        print(f"| `{scenario}` | `{strategy}` | {sum(t['solved'] for t in trials)}/{len(trials)} | {mean('noe'):.1f} | "
              f"{mean('variant_executions'):.0f} | {to_success} | {statistics.mean(sims):.0f} | "
              f"{mean('tac_sim_s'):.0f} | {mean('wall_s'):.1f} | {first} |")


if __name__ == "__main__":
    sys.exit(main())
