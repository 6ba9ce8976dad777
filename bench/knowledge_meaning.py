"""Does the learned domain plan right without costs?  (issue 22, docs/results.md)

For each scenario and seed: one run of the novelty world in the knowledge form asked
for (`context` or the paper's `costs`), then its learned domain is
  - planned by the agent itself with `--knowledge RUN --planner fd:lama-first` in the same
    world: a success is a solved run at NOE 0;
  - put in the strips dialect (`cpsdsl fmt-pddl --dialect strips`: no costs) and planned by
    each Unified Planning engine of `--engines` (default `up:pyperplan`; installed here also
    `up:pyperplan-opt`, `up:fast-downward`, `up:fast-downward-opt`), and that plan executed
    step by step in the same world with the learned controllers: a success is the goal
    holding at the end.

    python bench/knowledge_meaning.py --backend symbolic --seeds 0 1 2 --out runs/meaning
    python bench/knowledge_meaning.py --backend pybullet --seeds 0 --scenarios heavy_cover
    python bench/knowledge_meaning.py --backend pybullet --seeds 0 --forms context \
        --scenarios painted_covers three_covers burner mirrored_covers
    python bench/knowledge_meaning.py --backend symbolic --seeds 0 1 2 --forms context \
        --engines up:pyperplan up:pyperplan-opt up:fast-downward up:fast-downward-opt

The worlds for each kind of invented predicate: painted_covers (colour), three_covers (a
conjunction), round_covers (shape kind; symbolic only), mirrored_covers (width again, a
campaign's revision; tests/test_campaign.py).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from cpsdsl.cps.agent import Agent, Options
from cpsdsl.cps.run import load_knowledge, run_scenario
from cpsdsl.rundir.write import Trace
from cpsdsl.lang import load
from cpsdsl.pddl.dialect import DialectError, strips_domain, strips_problem
from cpsdsl.pddl.planner import PlannerError, resolve
from cpsdsl.pddl.read import read_file
from cpsdsl.world import open_world, world_options

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {  # name -> (novelty, symbolic rules)
    "heavy_cover": ("heavier", "kitchen"), "light_cover": ("lighter", "kitchen"), "burner": (None, "kitchen"),
    "cluttered_cover": (None, "kitchen"), "mixed_covers": ("heavier", "kitchen"),
    "look_alike_covers": ("heavier", "kitchen"), "tall_block": ("sand", "tall_block"),
    "painted_covers": ("heavier", "kitchen"), "three_covers": ("heavier", "kitchen"),
    "mirrored_covers": ("heavier", "kitchen"), "round_covers": ("heavier", "kitchen"),
    "crates_by_walls": (None, "walls"),
}


def engine_succeeds(engine: str, model, novelty, run: Path, backend: str, wopt: dict) -> bool | None:
    """The UP engine's plan of the strips dialect of the run's learned domain (no costs), executed
    in the world (None: the problem has no strips form, e.g. a negative goal no precondition negates)."""
    d, p = read_file(run / "domain.learned.pddl"), read_file(run / "problem.learned.pddl")
    try:
        strips = strips_domain(d), strips_problem(p, d)
    except DialectError:
        return None
    try:
        plan = resolve(engine).solve(*strips, timeout_s=120)
    except PlannerError:
        return False
    kb = load_knowledge(model, run)
    world = open_world(backend, model.world(novelty), **wopt)
    try:
        agent = Agent(model, world, Options(), Trace(None), kb=kb)
        state = agent.reset_world()
        done = agent.execute_plan(plan, state, 1)
        return done.failed_at is None and not agent.unmet_goal(done.state)
    finally:
        world.close()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="symbolic")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--forms", nargs="+", default=["costs", "context"])
    ap.add_argument("--engines", nargs="+", default=["up:pyperplan"], help="UP engines planning the strips dialect")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="meaning-"))
    rows = []
    for name in args.scenarios:
        novelty, rules = SCENARIOS[name]
        model = load(ROOT / "scenarios" / f"{name}.cps")
        novelty = novelty or model.default_novelty()
        wopt = world_options(args.backend, ROOT / "scenarios" / f"{rules}.rules.yaml" if args.backend == "symbolic"
                             else None)
        for form in args.forms:
            for seed in args.seeds:
                run = out / f"{name}-{form}-{seed}"
                s = run_scenario(model, novelty, Options(seed=seed, knowledge_form=form), run, backend=args.backend,
                                 world_options=wopt)
                row = {"scenario": name, "form": form, "seed": seed, "solved": s["solved"], "noe": s["noe"]}
                if s["solved"]:
                    again = run_scenario(model, novelty, Options(seed=seed, planner="fd:lama-first"),
                                         out / f"{name}-{form}-{seed}-lama", knowledge=run, backend=args.backend,
                                         world_options=wopt)
                    row["lama_noe0"] = again["solved"] and again["noe"] == 0
                    row["replay"] = {e: engine_succeeds(e, model, novelty, run, args.backend, wopt) for e in args.engines}
                rows.append(row)
                print(json.dumps(row), flush=True)
    print("\n| scenario | form | solved | lama-first NOE 0 | " + " | ".join(f"{e} (strips) plan succeeds"
                                                                      for e in args.engines) + " |")
    print("|---|---|---|---|" + "---|" * len(args.engines))
    for name in args.scenarios:
        for form in args.forms:
            mine = [r for r in rows if r["scenario"] == name and r["form"] == form]
            solved = [r for r in mine if r["solved"]]
            lama = sum(r["lama_noe0"] for r in solved)
            cells = []
            for e in args.engines:
                strips = [r["replay"][e] for r in solved if r["replay"][e] is not None]
                cells.append(f"{sum(strips)}/{len(strips)}" if strips else "no strips form")
            print(f"| `{name}` | {form} | {len(solved)}/{len(mine)} | {lama}/{len(solved)} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
