"""One row per scenario and strategy of a `cpsdsl bench` directory, with what informed's `rest`
part (a discovery judged by the whole rest of the plan) did in each trial.

    cpsdsl bench scenarios/crate_in_lane.cps scenarios/crate_aside.cps --strategy paper,informed-no-rest,informed --out DIR
    python bench/rest_table.py DIR

Reads DIR/trials.jsonl and each trial's trace (DIR/runs/*/trace.jsonl): solved fraction, NOE,
variant executions, TAC, wall seconds, the trials with a `blame` record that blamed a discovery
out of those where the check ran, and the success actions.  Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path


def blames(trace: Path) -> list[dict]:
    return [r for r in map(json.loads, trace.read_text().splitlines()) if r["type"] == "blame"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("bench")
    root = Path(ap.parse_args().bench)
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in map(json.loads, (root / "trials.jsonl").read_text().splitlines()):
        groups.setdefault((r["scenario"], r["strategy"]), []).append(r)
    print("| scenario | strategy | solved | NOE (mean) | variant executions (mean) | TAC sim s (mean) | wall s (mean) "
          "| trials with a `blame` record (blamed / checked) | success actions |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (scenario, strategy), rows in sorted(groups.items()):
        checks = [blames(root / "runs" / f"{scenario}-{strategy}-d{r['delta']}-t{r['trial']}" / "trace.jsonl")
                  for r in rows]
        blamed = sum(any(b["blamed"] for b in c) for c in checks)
        checked = sum(bool(c) for c in checks)
        actions = sorted({a for r in rows for a in r["success_actions"]})
        print(f"| `{scenario}` | `{strategy}` | {sum(r['solved'] for r in rows)}/{len(rows)} "
              f"| {statistics.mean(r['noe'] for r in rows):.1f} "
              f"| {statistics.mean(r['variant_executions'] for r in rows):.1f} "
              f"| {statistics.mean(r['tac_sim_s'] for r in rows):.1f} | {statistics.mean(r['wall_s'] for r in rows):.1f} "
              f"| {f'{blamed} / {checked}' if strategy.startswith('informed') and strategy != 'informed-no-rest' else '—'} "
              f"| {', '.join(f'`{a}`' for a in actions) or '—'} |")


if __name__ == "__main__":
    main()
