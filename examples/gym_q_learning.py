"""Tabular Q-learning on a scenario's world, through the Gymnasium environment (docs/gym.md).

The learner sees what the CPS agent sees (the ground atoms), picks a ground action
among the applicable ones (`action_masks()`) and, for a push, one of a few approach
angles; the symbolic backend decides what happens.  On heavy_cover's `heavier`
novelty the default push stalls, and the learner finds, as babbling does, that a push
from the far side takes the heavy cover off.  A few seconds on the symbolic backend:

    python examples/gym_q_learning.py
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from cpsdsl.gym import CPSEnv

HERE = Path(__file__).resolve().parent.parent
ANGLES = (0.0, 90.0, 180.0)  # push orientations the learner chooses among (degrees)


def choices(env: CPSEnv) -> list[tuple[int, float | None]]:
    """(ground action, push angle or None): the learner's discrete actions."""
    out = []
    for i, step in enumerate(env.ground_actions):
        angles = ANGLES if "orientation" in {p.name for p in env.model.action(step.name).controller.params} else (None,)
        out += [(i, a) for a in angles]
    return out


def act(env: CPSEnv, choice: tuple[int, float | None]) -> dict:
    index, angle = choice
    return env.make_action(index, **({} if angle is None else {"orientation": angle}))


def train(episodes: int = 150, seed: int = 0, alpha: float = 0.5, gamma: float = 0.95, epsilon: float = 0.3,
          scenario: Path = HERE / "scenarios/heavy_cover.cps", rules: Path = HERE / "scenarios/kitchen.rules.yaml"):
    """Q-values learned over `episodes`, and the environment (seeded: the same seed, the same table)."""
    env = CPSEnv(scenario, backend="symbolic", rules=rules, max_steps=6)
    rng = np.random.default_rng(seed)
    options = choices(env)
    q: dict[tuple, np.ndarray] = defaultdict(lambda: np.zeros(len(options)))
    for episode in range(episodes):
        obs, info = env.reset(seed=seed + episode)
        done = False
        while not done:
            state = tuple(obs["atoms"])
            allowed = [k for k, (i, _) in enumerate(options) if info["action_mask"][i]]
            greedy = max(allowed, key=lambda k: q[state][k])
            k = int(rng.choice(allowed)) if rng.random() < epsilon else greedy
            obs, reward, terminated, truncated, info = env.step(act(env, options[k]))
            target = reward if terminated else reward + gamma * q[tuple(obs["atoms"])].max()
            q[state][k] += alpha * (target - q[state][k])
            done = terminated or truncated
    return q, env, options


def greedy_rollout(q, env: CPSEnv, options) -> tuple[bool, list[str]]:
    """The learned policy, run once: solved?, and the steps it took."""
    obs, info = env.reset(seed=0)
    steps = []
    for _ in range(env.max_steps):
        allowed = [k for k, (i, _) in enumerate(options) if info["action_mask"][i]]
        k = max(allowed, key=lambda k: q[tuple(obs["atoms"])][k])
        obs, _, terminated, truncated, info = env.step(act(env, options[k]))
        steps.append(f"{info['action']} {info['settings']}")
        if terminated or truncated:
            return terminated, steps
    return False, steps


if __name__ == "__main__":
    q, env, options = train()
    solved, steps = greedy_rollout(q, env, options)
    print("learned policy:", *steps, sep="\n  ")
    print("solved" if solved else "not solved")
    env.close()
    sys.exit(0 if solved else 1)
