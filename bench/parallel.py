"""Parallel rollouts (`--jobs`) and the early stop (issue 25): the numbers of docs/results.md.

    python bench/parallel.py speedup [--jobs 1,2] [--strategy informed] [--backend pybullet] SCENARIO ...
    python bench/parallel.py controls [--strategies paper,informed,informed-no-flat] SCENARIO ...

`speedup` runs each scenario's default novelty once per `--jobs` value, one run after another
(seed 0), and prints the incubation's wall seconds (`incubation_wall_s`) and the whole run's,
each as a ratio to the first value's, with the machine's load average over the minute before each
run (other work shares the cores: a ratio is only what this machine gave then), and whether the
trace, the learned domain and controllers.yaml are byte-identical to the first run's.

`controls` runs each scenario once per strategy and prints its end, NOE, variants and wall
seconds, with the wall time as a ratio to the first strategy's, and any `search_end` reason of
the informed strategy's `flat` part (a control where margins move must show none).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

from cpsdsl.cps.options import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load

SAME = ("trace.jsonl", "domain.learned.pddl", "controllers.yaml")


def one(file: str, out: Path, backend: str, **options) -> dict:
    model = load(file)
    novelty = model.default_novelty()
    return run_scenario(model, novelty, Options(seed=0, **options), out, backend=backend)


def speedup(files: list[str], jobs: list[int], strategy: str, backend: str, folder: Path) -> None:
    print("| scenario | jobs | load (1 min) | variants | unread | incubation wall s | ratio | run wall s | ratio "
          "| byte-identical |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for file in files:
        base = None
        for n in jobs:
            out = folder / f"{Path(file).stem}-j{n}"
            load_avg = os.getloadavg()[0]
            s = one(file, out, backend, strategy=strategy, jobs=n)
            if base is None:
                base = (s, out)
            same = all((out / f).read_bytes() == (base[1] / f).read_bytes() for f in SAME)
            print(f"| {s['scenario']} | {n} | {load_avg:.2f} | {s['variant_executions']} | {s['rollouts_unread']} "
                  f"| {s['incubation_wall_s']:.1f} | {base[0]['incubation_wall_s'] / s['incubation_wall_s']:.2f}× "
                  f"| {s['wall_s']:.1f} | {base[0]['wall_s'] / s['wall_s']:.2f}× | {'yes' if same else 'NO'} |",
                  flush=True)


def controls(files: list[str], strategies: list[str], backend: str, folder: Path) -> None:
    print("| scenario | strategy | end | NOE | variants | wall s | wall ratio | flat stop |")
    print("|---|---|---|---|---|---|---|---|")
    for file in files:
        base = None
        for strategy in strategies:
            out = folder / f"{Path(file).stem}-{strategy}"
            s = one(file, out, backend, strategy=strategy)
            base = base or s
            recs = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
            flat = [r["reason"] for r in recs if r["type"] == "search_end" and r["reason"].startswith("margins flat")]
            print(f"| {s['scenario']} | {strategy} | {s['end'].split(' (')[0]} | {s['noe']} | {s['variant_executions']} "
                  f"| {s['wall_s']:.1f} | {s['wall_s'] / base['wall_s']:.2f} | {flat[0] if flat else '–'} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("speedup", "controls"))
    ap.add_argument("files", nargs="+")
    ap.add_argument("--jobs", default="1,2", help="speedup: the --jobs values, the first the baseline")
    ap.add_argument("--strategy", default="informed", help="speedup: the strategy")
    ap.add_argument("--strategies", default="paper,informed,informed-no-flat", help="controls: the first the baseline")
    ap.add_argument("--backend", default="pybullet")
    ap.add_argument("--out", type=Path, help="where the run directories go (default: a temporary folder)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="cpsdsl-parallel-") as tmp:
        folder = args.out or Path(tmp)
        if args.what == "speedup":
            speedup(args.files, [int(j) for j in args.jobs.split(",")], args.strategy, args.backend, folder)
        else:
            controls(args.files, args.strategies.split(","), args.backend, folder)


if __name__ == "__main__":
    main()
