"""Strategies against a baseline on the same trial seeds: the tables of docs/results.md (issue 11).

    python bench/paired.py [--base paper] [--trials N] ROWS.jsonl [ROWS.jsonl ...]

Rows of `cpsdsl bench` (any number of files: a bench's trials.jsonl, kept rows
under docs/results/) are paired by scenario and trial seed (`--trials N`: the
first N trials of each scenario only, as an ablation ran them).  For every scenario
and every strategy but the baseline, on the trials both ran: solved counts,
aNOE with a bootstrap CI, aTAC (simulated seconds), the TAC ratio (mean over
mean) with a paired bootstrap CI (the same trials resampled for both), and the
median variant executions (to success where the rows say so; rows of older
benches give every variant run).
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from cpsdsl.bench.report import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, CI_LEVEL, bootstrap_ci


def ratio_ci(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Percentile bootstrap interval of mean(b) / mean(a), resampling the paired trials together."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    idx = rng.integers(0, len(a), size=(BOOTSTRAP_RESAMPLES, len(a)))
    ratios = b[idx].mean(axis=1) / a[idx].mean(axis=1)
    lo, hi = np.percentile(ratios, [50 * (1 - CI_LEVEL), 50 * (1 + CI_LEVEL)])
    return float(lo), float(hi)


def variants(row: dict) -> float:
    to_success = row.get("variant_executions_to_success")
    return float(row["variant_executions"] if to_success is None else to_success)


def compare(rows: list[dict], base: str, trials: int | None = None) -> list[dict]:
    """One line per (scenario, strategy), the baseline's numbers beside each on the shared seeds."""
    by = defaultdict(dict)  # (scenario, strategy) -> seed -> row
    for r in rows:
        if r.get("status") == "ok" and (trials is None or r["trial"] < trials):
            by[r["scenario"], r["strategy"]][r["seed"]] = r
    out = []
    for (scenario, strategy), trials in sorted(by.items()):
        baseline = by.get((scenario, base), {})
        seeds = sorted(set(trials) & set(baseline)) if strategy != base else sorted(trials)
        if not seeds:
            continue
        pick = lambda group, key: np.array([float(group[s][key]) for s in seeds])  # noqa: E731
        line = {"scenario": scenario, "strategy": strategy, "trials": len(seeds),
                "solved": sum(trials[s]["solved"] for s in seeds),
                "noe": pick(trials, "noe").mean(), "noe_ci": bootstrap_ci(pick(trials, "noe")),
                "tac": pick(trials, "tac_sim_s").mean(),
                "variants_median": float(np.median([variants(trials[s]) for s in seeds]))}
        if strategy != base:
            a, b = pick(baseline, "tac_sim_s"), pick(trials, "tac_sim_s")
            line.update(base_solved=sum(baseline[s]["solved"] for s in seeds), base_noe=pick(baseline, "noe").mean(),
                        base_tac=a.mean(), tac_ratio=b.mean() / a.mean(), tac_ratio_ci=ratio_ci(a, b),
                        base_variants_median=float(np.median([variants(baseline[s]) for s in seeds])))
        out.append(line)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rows", nargs="+", type=Path)
    ap.add_argument("--base", default="paper", help="the strategy the others are paired with (default paper)")
    ap.add_argument("--trials", type=int, help="the first N trials of each scenario only")
    args = ap.parse_args()
    rows = [json.loads(line) for f in args.rows for line in f.read_text().splitlines() if line.strip()]
    print("| scenario | strategy | trials | solved | aNOE [95% CI] | aTAC (sim s) | TAC ratio [95% CI] "
          "| median variant executions |")
    print("|---|---|---|---|---|---|---|---|")
    for c in compare(rows, args.base, args.trials):
        noe = f"{c['noe']:.2f} [{c['noe_ci'][0]:.2f}, {c['noe_ci'][1]:.2f}]"
        if "tac_ratio" in c:
            lo, hi = c["tac_ratio_ci"]
            ratio = f"{c['tac_ratio']:.2f} [{lo:.2f}, {hi:.2f}]"
            print(f"| {c['scenario']} | {c['strategy']} | {c['trials']} | {c['base_solved']} → {c['solved']} "
                  f"| {c['base_noe']:.2f} → {noe} | {c['base_tac']:.1f} → {c['tac']:.1f} | {ratio} "
                  f"| {c['base_variants_median']:g} → {c['variants_median']:g} |")
        else:
            print(f"| {c['scenario']} | {c['strategy']} | {c['trials']} | {c['solved']} | {noe} | {c['tac']:.1f} | – "
                  f"| {c['variants_median']:g} |")


if __name__ == "__main__":
    main()
