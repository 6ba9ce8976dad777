"""How a run's cost grows with the scene (issue 25): the burner with distractor entities.

    python bench/scaling.py [--counts 0,5,10,20] [--strategies paper,informed] [--backend symbolic]
                            [--out DIR] [--plot docs/img/scaling-burner.png]

Writes `burner_d<N>.cps` into DIR/scenarios for each count N: scenarios/burner.cps with N
distractors added before its goal, cycling through a block (an `item`), a button and a mug (a
`container`) on a grid of the table's free half (y > 0), so each kind of thing the kitchen's
actions take grows with N (the block and the mug can be pushed, picked and shaken; the button
pressed).  None is needed for the goal.  Each file is checked strictly as a user's would be
(`cpsdsl check --strict`'s checker).  Then it runs each file once per strategy (seed 0, the
file's novelty; the symbolic backend reads scenarios/kitchen.rules.yaml) and prints a markdown
table of solved, NOE, variants executed and wall seconds against the count, and draws NOE,
variants and wall seconds against the count (a matplotlib PNG).  Wall seconds depend on the
machine's load; NOE and variants do not.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BURNER = ROOT / "scenarios" / "burner.cps"
RULES = ROOT / "scenarios" / "kitchen.rules.yaml"
# the table's free half (burner.cps uses y <= 0), within the arm's reach (0.3 .. 0.75 m from its base)
GRID_X = (0.34, 0.41, 0.48, 0.55, 0.62)
GRID_Y = (0.10, 0.18, 0.26, 0.34)
KINDS = (  # (name, declaration after `entity NAME :`)
    ("block", "item      box(0.04, 0.04, 0.04)      mass 0.3   friction 0.6"),
    ("knob", "button    button(0.05)               static"),
    ("mug", "container cylinder(r=0.03, h=0.07)   mass 0.8   friction 1.0"),
)
COLORS = ("yellow", "orange", "purple", "brown", "grey")


def distractors(n: int) -> list[str]:
    """`entity` lines of n distractors, one a grid point, row by row."""
    if n > len(GRID_X) * len(GRID_Y):
        raise SystemExit(f"at most {len(GRID_X) * len(GRID_Y)} distractors fit the grid")
    lines = []
    for i in range(n):
        kind, decl = KINDS[i % len(KINDS)]
        x, y = GRID_X[i % len(GRID_X)], GRID_Y[i // len(GRID_X)]
        name = f"{kind}_{i + 1}"
        lines.append(f"entity {name:8} : {decl}  at ({x:.2f}, {y:.2f})  color {COLORS[i % len(COLORS)]}")
    return lines


def scenario_text(n: int) -> str:
    """burner.cps with n distractors before its goal, under a name of its own."""
    text = BURNER.read_text()
    head, goal, tail = text.partition("\ngoal ")
    added = "\n".join(["", f"# {n} distractors (bench/scaling.py): nothing the goal needs", *distractors(n)]) if n else ""
    return (head.replace("scenario burner", f"scenario burner_d{n}") + added + "\n" + goal + tail)


def write_scenarios(counts: list[int], folder: Path) -> list[Path]:
    """The scenario files, each checked strictly (SystemExit naming the first diagnostic)."""
    from cpsdsl.lang.check import analyse

    folder.mkdir(parents=True, exist_ok=True)
    files = []
    for n in counts:
        path = folder / f"burner_d{n}.cps"
        path.write_text(scenario_text(n))
        _, report = analyse(path)
        if report.diagnostics:  # --strict: a warning too
            raise SystemExit(report.render())
        files.append(path)
    return files


def run(file: Path, strategy: str, backend: str, out: Path) -> dict:
    from cpsdsl.cps.options import Options
    from cpsdsl.cps.run import run_scenario
    from cpsdsl.lang import load
    from cpsdsl.world import world_options

    model = load(str(file))
    extra = world_options(backend, str(RULES) if backend == "symbolic" else None)
    return run_scenario(model, model.default_novelty(), Options(seed=0, strategy=strategy), out, backend=backend,
                        world_options=extra)


def plot(rows: list[dict], path: Path, backend: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for strategy in dict.fromkeys(r["strategy"] for r in rows):
        mine = [r for r in rows if r["strategy"] == strategy]
        for ax, key, label in zip(axes, ("noe", "variants", "wall_s"), ("NOE", "variants executed", "wall s")):
            ax.plot([r["count"] for r in mine], [r[key] for r in mine], marker="o", label=strategy)
            ax.set_xlabel("distractor entities")
            ax.set_title(label)
    axes[0].legend()
    fig.suptitle(f"burner with distractors ({backend} backend, seed 0)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=100)
    os.replace(tmp, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--counts", default="0,5,10,20")
    ap.add_argument("--strategies", default="paper,informed")
    ap.add_argument("--backend", default="symbolic")
    ap.add_argument("--out", type=Path, help="scenarios and run directories (default: a temporary folder)")
    ap.add_argument("--plot", type=Path, help="the PNG to draw (default: none)")
    args = ap.parse_args()
    folder = args.out or Path(tempfile.mkdtemp(prefix="cpsdsl-scaling-"))
    counts = [int(c) for c in args.counts.split(",")]
    files = write_scenarios(counts, folder / "scenarios")
    print(f"scenarios and runs: {folder}")
    print("| distractors | entities | strategy | solved | end | NOE | variants | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    for n, file in zip(counts, files):
        for strategy in args.strategies.split(","):
            s = run(file, strategy, args.backend, folder / f"{file.stem}-{strategy}")
            row = {"count": n, "strategy": strategy, "noe": s["noe"], "variants": s["variant_executions"],
                   "wall_s": s["wall_s"]}
            rows.append(row)
            print(f"| {n} | {5 + n} | {strategy} | {'yes' if s['solved'] else 'no'} | {s['end']} | {s['noe']} "
                  f"| {s['variant_executions']} | {s['wall_s']:.1f} |", flush=True)
    if args.plot:
        plot(rows, args.plot, args.backend)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
