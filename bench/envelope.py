"""Measurement (not a test): where on the table the Panda can grasp and push.

`within_reach` (REACH_M, 0.8 m) says where a body is *perceived* reachable; the
skills' own inverse kinematics (`sim.skills._require`, on the arm's kinematic
twin) decide where a grasp or a push can actually start.  This script runs the
real skills in PyBullet on a 5 cm box (0.2 kg) standing on a table level with
the arm's base, at distances d from the base along bearings phi, and prints
for each skill and bearing the distances at which it ran (ok) or failed, with
the failure's message.  The layout checks' envelope (`layout.GRASP_ENVELOPE_M`,
`layout.PUSH_ENVELOPE_M`) and docs/language.md ("The arm's envelope") come from
its output.

    python bench/envelope.py [--step 0.02]
"""

from __future__ import annotations

import argparse
import math

import cpsdsl
from cpsdsl.sim.world import PyBulletWorld

SCENARIO = """scenario envelope
use kitchen
robot panda at (0.0, 0.0)
table at (0.45, 0.0) size (1.3, 1.9) height 0.625
entity box1 : item box(0.05, 0.05, 0.05) mass 0.2 friction 0.8 at ({x:.4f}, {y:.4f})
goal shaken(box1)
"""
BEARINGS_DEG = tuple(range(-90, 91, 15))
SKILLS = {  # what is tried: (action, settings)
    "shake (grasp from above)": ("shake", {}),
    "push, 0 deg (away)": ("push", {"orientation": 0.0, "movement_magnitude": 0.03}),
    "push, 90 deg (down)": ("push", {"orientation": 90.0, "movement_magnitude": 0.01}),
    "push, 180 deg (toward)": ("push", {"orientation": 180.0, "movement_magnitude": 0.03}),
}


def attempt(d: float, phi: float, action: str, settings: dict) -> tuple[bool, str]:
    """Run one skill on the box at distance d, bearing phi (rad); (ok, message)."""
    model = cpsdsl.loads(SCENARIO.format(x=d * math.cos(phi), y=d * math.sin(phi)), name="envelope.cps")
    world = PyBulletWorld(model)
    try:
        a = model.action(action)
        # the skills read only their roles (push's and shake's target): push's `from` is not used
        r = world.execute(a, ("box1",) * len(a.params), settings)
        return r.ok, r.message
    finally:
        world.close()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--step", type=float, default=0.02)
    ap.add_argument("--from-m", type=float, default=0.10)
    ap.add_argument("--to-m", type=float, default=0.90)
    args = ap.parse_args()
    n = round((args.to_m - args.from_m) / args.step)
    radii = [round(args.from_m + i * args.step, 4) for i in range(n + 1)]
    for label, (action, settings) in SKILLS.items():
        for bearing in BEARINGS_DEG:
            oks = []
            for d in radii:
                ok, msg = attempt(d, math.radians(bearing), action, settings)
                oks.append(ok)
                print(f"{label:26s} phi={bearing:4d}  d={d:.2f}  {'ok' if ok else 'FAIL ' + msg}", flush=True)
            good = [d for d, ok in zip(radii, oks) if ok]
            span = f"{min(good):.2f}..{max(good):.2f} m" if good else "nowhere"
            gaps = [d for d in radii if good and min(good) < d < max(good) and d not in good]
            print(f"== {label}, phi={bearing}: ok at {span}" + (f" (but not at {gaps})" if gaps else ""), flush=True)


if __name__ == "__main__":
    main()
