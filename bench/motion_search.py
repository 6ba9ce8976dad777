"""The motion search alone, from a scenario's failure state: CMA-ES vs GP vs random search at equal rollouts.

    python bench/motion_search.py scenarios/sideways_crate.cps --backend pybullet --seeds 0 1 2
    python bench/motion_search.py scenarios/sideways_crate.cps --backend symbolic --seeds 0 1 2 > rows.jsonl
    python bench/motion_search.py --table rows.jsonl   # one markdown row per scenario, search and optimiser

Runs the first plan step of the novel world (which fails), then the informed strategy's motion
searches (`cpsdsl.cps.motion_search`, the same AEPs, generations, scores and stop rule as in a
run: one per action of the motion family and binding) from the state before it, for each optimiser
and seed, and prints one JSON line per search:
rollouts until a rollout met every missing effect (or the budget), its simulated seconds, the
best score.  It skips the variants of the known controllers that a run tries first (in
sideways_crate none of them works), so the optimisers can be compared at a cost a run's
grid would dwarf.  The agent's own acceptance adds the novelty condition, met by any rollout
that brings about a missing effect.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

import cpsdsl
from cpsdsl.cps import incubate, motion_search
from cpsdsl.cps.agent import Agent, Options
from cpsdsl.cps.executor import judge
from cpsdsl.rundir.write import Trace


def search(model, world, optimizer: str, seed: int) -> list[dict]:
    """Every search the strategy would start from the failure state, in its order (one per action of
    the motion family and binding), each to its end."""
    agent = Agent(model, world, Options(seed=seed, strategy="informed"), Trace(None))
    start = agent.reset_world()
    plan = agent.make_plan(start, None)
    token = world.save()
    step = plan.steps[0]
    _, _, verdict = agent.run_action(agent.kb[step.name], step.args, start)
    assert not verdict.ok, "the first step must fail in this world"
    inc = incubate.Incubation(1, incubate.diagnose(agent.kb, step, verdict.missing), plan=list(plan.steps),
                              failed_at=0)
    rng = np.random.default_rng(seed)  # each search's seed drawn from `seed`, as a run draws them from its own
    return [one(model, world, agent, token, aep, optimizer, seed)
            for aep in motion_search.motion_aeps(inc, agent.kb, agent.objects, rng)]


def one(model, world, agent, token, aep, optimizer: str, seed: int) -> dict:
    action = model.action(aep.action)
    specs = tuple(action.controller.spec(p) for p in aep.focus)
    tried = []
    while True:
        values = motion_search.generation(aep, specs, tried, optimizer)
        if not values:
            break
        for value in values:
            before = agent.restore_world(token)
            r = world.execute(action, aep.args, dict(zip(aep.focus, value)))
            seen = world.observe()
            margins = agent.margins(aep.goal)
            v = judge((), before, seen, r.ok, r.message)
            ok = r.ok and motion_search.achieved(aep.goal, v.unexpected)
            tried.append((value, incubate.Outcome(r.ok, seen, motion_search.score(margins, seen), r.sim_s), ok))
    return {"scenario": model.name, "optimizer": optimizer, "seed": seed, "search": f"{aep.action}({', '.join(aep.args)})",
            "solved": any(a for _, _, a in tried), "rollouts": len(tried),
            "sim_s": round(sum(o.sim_s for _, o, _ in tried), 1),
            "best": round(max(o.score for _, o, _ in tried), 4),
            "reason": motion_search.ended(aep, specs, tried, optimizer)}


def table(rows: list[dict]) -> str:
    """The optimisers side by side: per scenario, search and optimiser, the searches solved, the
    rollouts to success (median and range) and the mean simulated seconds of a search."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r.get("scenario", "?"), r["search"], r["optimizer"]), []).append(r)
    out = ["| scenario | search | optimiser | solved | rollouts to success (median, range) | sim s (mean) |",
           "|---|---|---|---|---|---|"]
    for (scenario, what, optimizer), rs in groups.items():
        won = sorted(r["rollouts"] for r in rs if r["solved"])
        to = f"{float(np.median(won)):g} ({won[0]}–{won[-1]})" if won else "—"
        sim = sum(r["sim_s"] for r in rs) / len(rs)
        out.append(f"| `{scenario}` | `{what}` | {optimizer} | {len(won)}/{len(rs)} | {to} | {sim:.0f} |")
    return "\n".join(out)


def main() -> None:
    if sys.argv[1:2] == ["--table"]:
        print(table([json.loads(line) for path in sys.argv[2:] for line in open(path) if line.strip()]))
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("--backend", default="pybullet")
    ap.add_argument("--rules")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--optimizers", nargs="+", default=list(motion_search.OPTIMIZERS))
    a = ap.parse_args()
    model = cpsdsl.load(a.scenario)
    for optimizer in a.optimizers:
        for seed in a.seeds:
            world = cpsdsl.open_world(model, model.default_novelty(), backend=a.backend,
                                      **({"rules": a.rules} if a.rules else {}))
            try:
                for row in search(model, world, optimizer, seed):
                    print(json.dumps(row), flush=True)
            finally:
                world.close()


if __name__ == "__main__":
    sys.exit(main())
