"""The scenario library in MuJoCo beside PyBullet, and knowledge across the two (issue 28).

    python bench/engines.py [--out DIR] [--seed 0] [--max-sim-s 1500] SCENARIO ...
    python bench/engines.py --seeds 0,1,2 [--out DIR] SCENARIO ...

For each scenario, one `cpsdsl run` after another (never two at once: the machine is shared):

1. the original world in MuJoCo (it must be solved at NOE 0);
2. the default novelty without incubation in MuJoCo and in PyBullet (MuJoCo's must fail where
   PyBullet's does);
3. the novelty with `--strategy informed` in each engine;
4. each engine's informed run as `--knowledge` in the other.

A world an engine refuses (exit 2) is reported with its reason
and nothing more is run for it.  Each run's directory is DIR/SCENARIO/STEP; a run whose
summary.json is there already is read, not run again, so a bench cut short resumes.  The table
goes to stdout (markdown, docs/results.md's) and its rows to DIR/rows.jsonl.

With `--seeds` only step 3 runs, once per seed, and the table is each engine's solved count,
aNOE and aTAC over those seeds (the runs of seed 0 are those of the first form).

A discovery (a learned action of one engine's informed run) *carries over* when the other
engine's run with that knowledge executes it in its successful plan, and is an *engine
artefact* when that run plans it and it fails there (it is among the run's failures).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ENGINES = ("mujoco", "pybullet")
SHORT = {"mujoco": "MJ", "pybullet": "PB"}
REFUSED = 2  # the CLI's exit status for input it will not take


class Refused(Exception):
    """The engine would not take the world (exit 2); the CLI's reason."""


def run(file: str, out: Path, backend: str, *flags: str, seed: int, max_sim_s: float) -> dict:
    """One `cpsdsl run`, or the summary of the one already in `out`; Refused for a world the
    engine will not take (also remembered in `out`.refused)."""
    summary = out / "summary.json"
    refusal = out.with_name(out.name + ".refused")
    if summary.is_file():
        return json.loads(summary.read_text())
    if refusal.is_file():
        raise Refused(refusal.read_text())
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "cpsdsl", "run", file, "--backend", backend, "--seed", str(seed),
           "--max-sim-s", str(max_sim_s), "--out", str(out), "--json", *flags]
    done = subprocess.run(cmd, capture_output=True, text=True, env=os.environ.copy())
    if done.returncode == REFUSED and not summary.is_file():
        refusal.write_text(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "refused")
        raise Refused(refusal.read_text())
    if not summary.is_file():
        raise SystemExit(f"{' '.join(cmd)} failed (exit {done.returncode}):\n{done.stderr}")
    return json.loads(summary.read_text())


def verdict(learned: list[str], other: dict) -> tuple[list[str], list[str]]:
    """Which of one engine's discoveries the other engine's run with them used, and which failed there."""
    failed = set(other.get("failures", []))
    used = set(other.get("success_actions", [])) if other.get("solved") else set()
    return [a for a in learned if a in used and a not in failed], [a for a in learned if a in failed]


def step_dir(folder: Path, file: str, step: str, seed: int) -> Path:
    """Where one run of the bench goes: DIR/SCENARIO/STEP, with the seed's number unless it is 0."""
    return folder / Path(file).stem / (step if seed == 0 else f"{step}-seed{seed}")


def scenario(file: str, folder: Path, seed: int, max_sim_s: float) -> dict:
    name = Path(file).stem
    go = lambda step, backend, *flags: run(file, step_dir(folder, file, step, seed), backend, *flags,  # noqa: E731
                                             seed=seed, max_sim_s=max_sim_s)
    row: dict = {"scenario": name, "seed": seed}
    try:
        return _scenario(row, file, folder, go)
    except Refused as e:
        return {**row, "refused": str(e)}


def _scenario(row: dict, file: str, folder: Path, go) -> dict:
    seed = row["seed"]
    original = go("original-mujoco", "mujoco", "--original")
    row["original_noe"] = original["noe"] if original["solved"] else None
    informed = {}
    for e in ENGINES:
        fails = go(f"novelty-{e}", e, "--no-incubation")
        row[f"novelty_fails_{e}"] = not fails["solved"]
        informed[e] = go(f"informed-{e}", e, "--strategy", "informed")
        row[f"informed_{e}"] = {k: informed[e][k] for k in ("solved", "noe", "tac_sim_s", "learned_actions")}
    for e, other in (("mujoco", "pybullet"), ("pybullet", "mujoco")):
        source = step_dir(folder, file, f"informed-{other}", seed)
        if not informed[other]["solved"]:
            continue
        k = go(f"{e}-with-{other}", e, "--strategy", "informed", "--knowledge", str(source))
        carried, artefacts = verdict(informed[other]["learned_actions"], k)
        row[f"{e}_with_{other}"] = {"solved": k["solved"], "noe": k["noe"], "carried": carried,
                                    "artefacts": artefacts, "learned": k["learned_actions"]}
    return row


def cell(result: dict | None) -> str:
    if result is None:
        return "—"
    if not result["solved"]:
        return f"unsolved (NOE {result['noe']})"
    return f"NOE {result['noe']}"


def informed_cell(r: dict) -> str:
    """Solved / NOE / TAC and what was learned (of an unsolved run, how many: its babble's by-products)."""
    head = f"{'solved' if r['solved'] else 'unsolved'} / {r['noe']} / {r['tac_sim_s']:.1f}"
    if r["learned_actions"] and not r["solved"]:
        return head + f" ({len(r['learned_actions'])} learned, none reaching the goal)"
    return head + (f" `{', '.join(r['learned_actions'])}`" if r["learned_actions"] else "")


def discoveries(row: dict) -> str:
    notes = []
    for e, other in (("mujoco", "pybullet"), ("pybullet", "mujoco")):
        k = row.get(f"{e}_with_{other}")
        if k is None:
            continue
        for a in k["carried"]:
            notes.append(f"{SHORT[other]} `{a}` carries over")
        for a in k["artefacts"]:
            notes.append(f"{SHORT[other]} `{a}` is {SHORT[other]}'s artefact")
    return "; ".join(notes) or "—"


def table(rows: list[dict]) -> str:
    lines = ["| scenario | original NOE (MJ) | novelty fails? MJ / PB | informed MJ: solved / NOE / TAC s "
             "| informed PB: solved / NOE / TAC s | MJ with PB's knowledge | PB with MJ's knowledge "
             "| discoveries |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "refused" in r:
            lines.append(f"| {r['scenario']} | refused: {r['refused'].removeprefix('cpsdsl: error: ')} | | | | | | |")
            continue
        yes = lambda b: "yes" if b else "**no**"  # noqa: E731
        lines.append(" | ".join([
            f"| {r['scenario']}", "—" if r["original_noe"] is None else str(r["original_noe"]),
            f"{yes(r['novelty_fails_mujoco'])} / {yes(r['novelty_fails_pybullet'])}",
            informed_cell(r["informed_mujoco"]), informed_cell(r["informed_pybullet"]),
            cell(r.get("mujoco_with_pybullet")), cell(r.get("pybullet_with_mujoco")), discoveries(r)]) + " |")
    return "\n".join(lines)


def seeds(files: list[str], folder: Path, seed_list: list[int], max_sim_s: float) -> str:
    """Informed in each engine on every seed: solved, aNOE and aTAC (mean TAC of all runs, simulated s)."""
    lines = ["| scenario | engine | seeds | solved | aNOE | aTAC (sim s) | NOE per seed |", "|---|---|---|---|---|---|---|"]
    for file in files:
        for e in ENGINES:
            try:
                runs = [run(file, step_dir(folder, file, f"informed-{e}", s), e, "--strategy", "informed", seed=s,
                            max_sim_s=max_sim_s) for s in seed_list]
            except Refused as why:
                lines.append(f"| {Path(file).stem} | {e} | refused: {why} | | | | |")
                continue
            noes = [r["noe"] for r in runs]
            lines.append(f"| {Path(file).stem} | {e} | {','.join(map(str, seed_list))} | "
                         f"{sum(r['solved'] for r in runs)}/{len(runs)} | {sum(noes) / len(runs):.2f} | "
                         f"{sum(r['tac_sim_s'] for r in runs) / len(runs):.1f} | {' '.join(map(str, noes))} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--out", type=Path, default=Path("runs/engines"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", help="comma-separated seeds: informed in each engine on each (aNOE, aTAC)")
    ap.add_argument("--max-sim-s", type=float, default=1500.0, help="each run's budget of simulated seconds")
    args = ap.parse_args()
    if args.seeds:
        print(seeds(args.scenarios, args.out, [int(s) for s in args.seeds.split(",")], args.max_sim_s))
        return
    rows = []
    for file in args.scenarios:
        rows.append(scenario(file, args.out, args.seed, args.max_sim_s))
        print(f"{rows[-1]['scenario']}: done", file=sys.stderr, flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    print(table(rows))


if __name__ == "__main__":
    main()
