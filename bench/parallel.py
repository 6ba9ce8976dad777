"""Parallel rollouts (`--jobs`) and the early stop (issue 25): the numbers of docs/results.md.

    python bench/parallel.py speedup [--jobs 1,2] [--strategy informed] [--backend pybullet] [SCENARIO ...]
    python bench/parallel.py controls [--strategies paper,informed,informed-no-flat] SCENARIO ...
    python bench/parallel.py library [SCENARIO ...]
    python bench/parallel.py order [--seeds 0,1,2] SCENARIO ...

`speedup` runs each scenario's default novelty (default: issue 25's three, from the checkout's
root) once per `--jobs` value, one run after another (seed 0), and prints the machine (cores,
processor, versions), then per run the incubation's wall seconds (`incubation_wall_s`) and the
whole run's, each as a ratio to the first value's, the CPU seconds of this process and its
workers, the 1-minute load average before and after the run and whether it stayed within the
cores the run's jobs leave free (other work shares the cores: a ratio is only what this
machine gave then), and whether the trace, the learned domain and controllers.yaml are
byte-identical to the first run's; last, one verdict line a scenario against the 1.8× target.

`controls` runs each scenario once per strategy and prints its end, NOE, variants and wall
seconds, with the wall time as a ratio to the first strategy's, and any `search_end` reason of
the informed strategy's `flat` part (a control where margins move must show none).

`library` runs each scenario (default: every scenarios/*.cps) under `informed-no-flat` and `informed`
on the symbolic backend (its own rules file, else its domain's) and says where the early stop
changes the result (solved, NOE): what having it on by default costs.

`order` runs each scenario (symbolic) under `informed` and `informed-ordered` (the finer passes and
the joint search by margin progress) for each seed and prints solved, NOE and the variants to the
end of the run, per seed and summed: what ordering by margin progress buys.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import tempfile
from importlib.metadata import version
from pathlib import Path

from cpsdsl.cps.options import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.world import world_options

SAME = ("trace.jsonl", "domain.learned.pddl", "controllers.yaml")
SPEEDUP = ("scenarios/heavy_tenth_push.cps", "scenarios/narrow_window.cps", "scenarios/burner.cps")  # issue 25's three


def one(file: str, out: Path, backend: str, **options) -> dict:
    model = load(file)
    novelty = model.default_novelty()
    extra = world_options(backend, str(rules_for(Path(file)))) if backend == "symbolic" else {}
    return run_scenario(model, novelty, Options(**{"seed": 0, **options}), out, backend=backend, world_options=extra)


def rules_for(path: Path) -> Path:
    """The symbolic backend's rules for a scenario: its own file (NAME.rules.yaml), else its domain's."""
    domain = next((line.split()[1] for line in path.read_text().splitlines() if line.startswith("use ")), "")
    for rules in (path.with_suffix(".rules.yaml"), path.parent / f"{domain}.rules.yaml"):
        if rules.is_file():
            return rules
    raise SystemExit(f"{path}: no rules file for the symbolic backend ({path.with_suffix('.rules.yaml').name} or "
                     f"{domain}.rules.yaml)")


def speedup(files: list[str], jobs: list[int], strategy: str, backend: str, folder: Path) -> None:
    cores = len(os.sched_getaffinity(0))
    print(f"machine: {cores} cores for this process ({os.cpu_count()} in all), {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}, pybullet {version('pybullet')}, load average now "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} (1, 5, 15 min)")
    print(f"a ratio counts only where the other work left the run its cores: the 1-minute load before it at most "
          f"cores - jobs + 0.5 (the 'free' column; the load after it includes the run's own); {strategy}, {backend}, seed 0, the scenarios' default novelties, runs one after another")
    print("| scenario | jobs | load before → after (1 min) | free | variants | unread | incubation wall s | ratio "
          "| run wall s | ratio | CPU s (this + workers) | byte-identical |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    verdicts = []
    for file in files:
        base = None
        for n in jobs:
            out = folder / f"{Path(file).stem}-j{n}"
            load_before = os.getloadavg()[0]
            cpu0 = _cpu_s()
            s = one(file, out, backend, strategy=strategy, jobs=n)
            cpu, load_after = _cpu_s() - cpu0, os.getloadavg()[0]
            if base is None:
                base = (s, out)
            same = all((out / f).read_bytes() == (base[1] / f).read_bytes() for f in SAME)
            free = load_before <= cores - n + 0.5
            ratio = base[0]["incubation_wall_s"] / max(s["incubation_wall_s"], 1e-6)  # symbolic: 0.0 s
            print(f"| {s['scenario']} | {n} | {load_before:.2f} → {load_after:.2f} | {'yes' if free else 'NO'} "
                  f"| {s['variant_executions']} | {s['rollouts_unread']} "
                  f"| {s['incubation_wall_s']:.1f} | {ratio:.2f}× "
                  f"| {s['wall_s']:.1f} | {base[0]['wall_s'] / max(s['wall_s'], 1e-6):.2f}× | {cpu:.1f} | {'yes' if same else 'NO'} |",
                  flush=True)
            if n != jobs[0]:
                verdicts.append((s["scenario"], n, ratio, free, same))
    for scenario, n, ratio, free, same in verdicts:
        print(f"{scenario}: incubation speed-up at --jobs {n} over --jobs {jobs[0]} = {ratio:.2f}× (issue 25's target "
              f"≥ 1.8× at 2); {'measured on free cores' if free else 'NOT on free cores: the machine was loaded'}; "
              f"{'byte-identical' if same else 'OUTPUTS DIFFER'}")


def _cpu_s() -> float:
    """CPU seconds of this process and of its children that have ended (the rollout workers)."""
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + children.ru_utime + children.ru_stime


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


def library(files: list[str], folder: Path) -> None:
    """`informed-no-flat` against `informed` on the symbolic backend, scenario by scenario (each with its
    own rules file, else its domain's): where the early stop changes a result."""
    print("| scenario | informed-no-flat: solved, NOE, variants | informed: solved, NOE, variants | same result "
          "| flat stop |")
    print("|---|---|---|---|---|")
    for file in files:
        path = Path(file)
        try:
            rules_for(path)
        except SystemExit as e:
            print(f"| {path.stem} | {e} | | | |", flush=True)
            continue
        got = {}
        for strategy in ("informed-no-flat", "informed"):
            out = folder / f"{path.stem}-{strategy}"
            got[strategy] = (one(file, out, "symbolic", strategy=strategy), out)
        (a, _), (b, out) = got["informed-no-flat"], got["informed"]
        recs = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
        flat = [r["reason"][:60] for r in recs if r["type"] == "search_end" and r["reason"].startswith("margins flat")]
        same = (a["solved"], a["noe"]) == (b["solved"], b["noe"])
        print(f"| {path.stem} | {a['solved']}, {a['noe']}, {a['variant_executions']} | {b['solved']}, {b['noe']}, "
              f"{b['variant_executions']} | {'yes' if same else 'NO'} | {flat[0] if flat else '–'} |", flush=True)


def order(files: list[str], seeds: list[int], folder: Path) -> None:
    """`informed` against `informed-ordered`, seed by seed, on the symbolic backend."""
    print("| scenario | seed | informed: solved, NOE, variants | informed-ordered: solved, NOE, variants |")
    print("|---|---|---|---|")
    total = {"informed": 0, "informed-ordered": 0}
    for file in files:
        for seed in seeds:
            got = {}
            for strategy in total:
                got[strategy] = one(file, folder / f"{Path(file).stem}-{seed}-{strategy}", "symbolic",
                                    strategy=strategy, seed=seed)
                total[strategy] += got[strategy]["variant_executions"]
            a, b = got["informed"], got["informed-ordered"]
            print(f"| {Path(file).stem} | {seed} | {a['solved']}, {a['noe']}, {a['variant_executions']} "
                  f"| {b['solved']}, {b['noe']}, {b['variant_executions']} |", flush=True)
    print(f"| all | | {total['informed']} variants | {total['informed-ordered']} variants |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("speedup", "controls", "library", "order"))
    ap.add_argument("files", nargs="*", help=f"speedup's default: {' '.join(SPEEDUP)}")
    ap.add_argument("--jobs", default="1,2", help="speedup: the --jobs values, the first the baseline")
    ap.add_argument("--strategy", default="informed", help="speedup: the strategy")
    ap.add_argument("--strategies", default="paper,informed,informed-no-flat", help="controls: the first the baseline")
    ap.add_argument("--backend", default="pybullet")
    ap.add_argument("--seeds", default="0,1,2", help="order: the seeds")
    ap.add_argument("--out", type=Path, help="where the run directories go (default: a temporary folder)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="cpsdsl-parallel-") as tmp:
        folder = args.out or Path(tmp)
        if args.what == "speedup":
            speedup(args.files or list(SPEEDUP), [int(j) for j in args.jobs.split(",")], args.strategy, args.backend, folder)
        elif args.what == "order":
            order(args.files, [int(x) for x in args.seeds.split(",")], folder)
        elif args.what == "library":
            library(args.files or sorted(str(f) for f in Path("scenarios").glob("*.cps")), folder)
        else:
            controls(args.files, args.strategies.split(","), args.backend, folder)


if __name__ == "__main__":
    main()
