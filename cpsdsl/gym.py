"""A Gymnasium environment over a scenario: the CPS problem as a learning problem.

The paper's future work asks for new controllers learned with RL.  `CPSEnv`
offers a scenario's world to any Gymnasium learner with the agent's own view
of it: ground atoms in, a plan action with its controller settings out, and
the world (PyBullet physics or the symbolic rules) deciding what happens.

* Observation, a `Dict`: ``"atoms"``, `MultiBinary` over `env.atoms` -- every
  predicate of the model on every type-correct tuple of the objects the world
  shows at construction, predicates in declaration order, tuples in
  `itertools.product` order of the sorted object names; with ``poses=True``
  also ``"poses"``, a float32 `Box` of shape (entities, 3) with each entity's
  centre in metres (order `env.entities`; zeros for an entity not present)
  and ``"present"``, `MultiBinary` of the same entities.
* Action, a `Dict`: ``"action"``, `Discrete` over `env.ground_actions` (each
  model action on each type-correct tuple of objects, the same orders), and
  ``"params"``, a `Dict` per parameterisable action of a `Dict` per
  controller parameter: continuous -> a scalar float64 `Box(lower, upper)` in
  the declared unit, discrete -> `Discrete(len(choices))`.  Only the chosen
  action's parameters are used.  `env.make_action` builds one from names.
* Reward: GOAL_REWARD when the goal holds after a step (terminated), else
  STEP_COST.  A controller failure is an ordinary step; a world that stops
  being physical (`ground.WorldDiverged`) ends the episode with STEP_COST and
  nothing observed.  Truncated after `max_steps` steps (the registered spec's
  `max_episode_steps` is the same MAX_STEPS); a `step` after the episode ended
  raises until `reset`, as Gymnasium's order enforcing does before a reset.
* Preconditions: `info["action_mask"]` (and `action_masks()`, as maskable-PPO
  learners ask for it) marks the ground actions whose PDDL preconditions hold
  in what the agent observes (plus the scenario's `init` facts).  With
  ``enforce_preconditions=True`` (the default) an action outside the mask is
  not executed: the world stays as it is, the step costs INAPPLICABLE_COST and
  `info["applicable"]` is False; with False the world alone decides, as a
  robot without a symbolic model would be.
* `reset(seed=...)` restores the world's time-zero state; with ``jitter=True``
  the scenario's declared jitter is drawn from the seeded `np_random` into a
  fresh world, so the same seed gives the same episode.

Gymnasium 1.x dropped plugin entry points, so the id is registered when this
module is imported: ``import cpsdsl.gym`` then ``gymnasium.make(ENV_ID, ...)``,
or ``gymnasium.make("cpsdsl.gym:" + ENV_ID, ...)``, which imports it.
See docs/gym.md.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping

import gymnasium
import numpy as np
from gymnasium import spaces

from .cps.executor import effects_met, fact_text, ground_literals, literal_text
from .ground import DIVERGED_M, WorldDiverged
from .lang import load
from .model import LOCATION_TYPE, Fact, Model, Param, ParamSpec
from .pddl.planner import Step
from .jitter import apply_jitter
from .symbolic.rules import Rule
from .world import BACKENDS, DEFAULT_BACKEND, World, open_world, world_options

__all__ = ["CPSEnv", "ENV_ID", "GOAL_REWARD", "INAPPLICABLE_COST", "MAX_STEPS", "RENDER_SIZE", "STEP_COST"]

ENV_ID = "cpsdsl/Scenario-v0"
GOAL_REWARD = 1.0
STEP_COST = -0.01  # every step that does not reach the goal: shorter solutions are better
INAPPLICABLE_COST = -0.05  # an action whose preconditions do not hold, refused without touching the world
MAX_STEPS = 20
SIM_S_DIGITS = 9
RENDER_SIZE = (320, 240)  # width, height of an rgb_array frame: small enough for a video of every step


class CPSEnv(gymnasium.Env):
    """One scenario's world as a Gymnasium environment (see the module docstring)."""

    # a frame per step, and a step is one skill of a few simulated seconds: 1 fps plays a rollout
    # back near its own pace.  Only PyBullet has a camera (the instance's metadata says which).
    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, scenario: str | Path | Model, novelty: str | None = None, original: bool = False,
                 backend: str = DEFAULT_BACKEND, rules: str | Path | tuple[Rule, ...] | None = None,
                 max_steps: int = MAX_STEPS, poses: bool = False, jitter: bool = False, render_mode: str | None = None,
                 enforce_preconditions: bool = True):
        """`scenario` is a .cps file or a loaded Model; the world is its first novelty unless `novelty`
        names another or `original` asks for none.  `rules` (a YAML file or `Rule`s) are the symbolic
        backend's outcomes."""
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"CPSEnv renders only render_mode 'rgb_array', not {render_mode!r}")
        if render_mode and backend != "pybullet":
            raise ValueError(f"render_mode 'rgb_array' needs the pybullet backend (the {backend} world has no camera)")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_modes": self.metadata["render_modes"] if backend == "pybullet" else []}
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ValueError(f"max_steps must be a whole number >= 1, not {max_steps!r}")
        self.model = scenario if isinstance(scenario, Model) else load(scenario)
        self.world_model = self.model.world(_novelty(self.model, novelty, original))
        if jitter and not self.world_model.jitter:
            raise ValueError(f"{self.model.source or self.model.name} declares no jitter to draw")
        if not isinstance(enforce_preconditions, bool):
            raise ValueError(f"enforce_preconditions must be True or False, not {enforce_preconditions!r}")
        self.backend, self.max_steps, self.poses, self.jitter = backend, max_steps, poses, jitter
        self.enforce_preconditions = enforce_preconditions
        self._options = _world_options(backend, rules)
        self.world: World | None = open_world(backend, self.world_model, **self._options)  # None once closed
        objects = self._open().objects()  # what the agent sees of the world: fixed for the environment's life
        self.entities = tuple(n for n, t in objects.items() if t != LOCATION_TYPE)
        self.atoms = tuple(Fact(p.name, args) for p in self.model.predicates
                           for args in _tuples(self.model, objects, p.params))
        self.ground_actions = tuple(Step(a.name, args) for a in self.model.actions
                                    for args in _tuples(self.model, objects, a.params))
        if not self.ground_actions:
            raise ValueError(f"{self.model.source or self.model.name}: no action applies to the world's objects")
        self._known = frozenset(self.atoms)
        self._by_text = {str(s): i for i, s in enumerate(self.ground_actions)}
        self.observation_space = spaces.Dict(self._observation_spaces())
        self.action_space = spaces.Dict({
            "action": spaces.Discrete(len(self.ground_actions)),
            "params": spaces.Dict({a.name: spaces.Dict({s.name: _spec_space(s) for s in a.controller.params})
                                   for a in self.model.actions if a.parameterisable}),
        })
        self._pre = tuple(ground_literals(self.model.action(s.name).pre,
                                          tuple(p.name for p in self.model.action(s.name).params), s.args)
                          for s in self.ground_actions)
        self._init = frozenset(self.model.problem.init)
        self._steps, self._episode_sim_s, self._diverged, self._ended = 0, 0.0, False, False
        self._state = self._open().observe()

    def _observation_spaces(self) -> dict[str, spaces.Space]:
        out: dict[str, spaces.Space] = {"atoms": spaces.MultiBinary(len(self.atoms))}
        if self.poses:
            # every pose lies within DIVERGED_M of the arm's base, or the world has diverged (`ground.check_physical`)
            base = np.array([self.model.robot.x, self.model.robot.y, 0.0], np.float32)
            low = np.tile(base - DIVERGED_M, (len(self.entities), 1))
            out["poses"] = spaces.Box(low, low + 2 * DIVERGED_M, dtype=np.float32)
            out["present"] = spaces.MultiBinary(len(self.entities))
        return out

    # -- the Gymnasium interface -------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """The world at time zero (jitter, if on, drawn from the seed); no options are taken."""
        super().reset(seed=seed)
        if options:
            raise ValueError(f"CPSEnv.reset takes no options, got {sorted(options)}")
        if self.jitter:
            self._open().close()
            self.world = open_world(self.backend, apply_jitter(self.world_model, self.np_random), **self._options)
        else:
            self._open().reset()
        self._steps, self._episode_sim_s, self._diverged, self._ended = 0, 0.0, False, False
        self._state = self._open().observe()
        return self._observation(self._state, self._bodies()), self._info(self._state)

    def action_masks(self) -> np.ndarray:
        """Which ground actions are applicable now (bool, one per `ground_actions`): their
        preconditions hold in the observed atoms and the scenario's `init` facts."""
        return self._mask(self._state).astype(bool)

    def step(self, action):
        """Run the chosen ground action's skill with its settings; the world decides the outcome."""
        if self._diverged:
            raise RuntimeError("the world stopped being physical in this episode; call reset()")
        if self._ended:
            raise RuntimeError("the episode has ended (terminated or truncated); call reset()")
        index, settings = self._decode(action)
        step = self.ground_actions[index]
        act = self.model.action(step.name)
        if self.enforce_preconditions and not self._mask(self._state)[index]:
            return self._refused(index, settings)
        result = self._open().execute(act, step.args, settings)
        try:
            bodies = self._bodies()
            after = self._open().observe()
        except WorldDiverged as e:  # nothing observed can be trusted: `not at(cover, loc_a)` would hold trivially
            self._diverged, bodies, after = True, {}, frozenset()
            result = replace(result, ok=False, message=str(e))
        effects = ground_literals(act.eff, tuple(p.name for p in act.params), step.args)
        missing = effects_met(effects, after)
        # to the nanosecond: PyBullet's sim_s is a difference of absolute clock readings, whose last
        # bits depend on how long the world has run, and equal steps must give equal infos
        sim_s = round(result.sim_s, SIM_S_DIGITS)
        self._state = after
        self._steps += 1
        self._episode_sim_s += sim_s
        solved = not self._diverged and not effects_met(self.model.problem.goal, after)
        terminated = solved or self._diverged
        truncated = not terminated and self._steps >= self.max_steps
        self._ended = terminated or truncated
        info = {**self._info(after), "action": str(step), "settings": settings, "ok": result.ok,
                "message": result.message, "missing": list(missing), "sim_s": sim_s,
                "diverged": self._diverged, "applicable": True}
        reward = GOAL_REWARD if solved else STEP_COST
        return self._observation(after, bodies), reward, terminated, truncated, info

    def _refused(self, index: int, settings: dict[str, float | str]):
        """An inapplicable action under enforced preconditions: a step in which nothing moves."""
        self._steps += 1
        truncated = self._steps >= self.max_steps
        self._ended = truncated
        unmet = ", ".join(map(literal_text, self._unmet(index)))
        info = {**self._info(self._state), "action": str(self.ground_actions[index]), "settings": settings, "ok": False,
                "message": f"preconditions do not hold: {unmet}", "missing": [], "sim_s": 0.0,
                "diverged": False, "applicable": False}
        return self._observation(self._state, self._bodies()), INAPPLICABLE_COST, False, truncated, info

    def _unmet(self, index: int):
        known = self._state | self._init
        return [lit for lit in self._pre[index] if (Fact(lit.predicate, lit.args) in known) != lit.positive]

    def _mask(self, atoms: frozenset[Fact]) -> np.ndarray:
        known = atoms | self._init
        return np.array([all((Fact(lit.predicate, lit.args) in known) == lit.positive for lit in pre)
                         for pre in self._pre], dtype=np.int8)

    def render(self):
        """What `cpsdsl render`'s fixed camera sees now (RENDER_SIZE, RGB); None without render_mode."""
        if self.render_mode is None:
            return None
        from .sim.render import camera_image

        return camera_image(self._open(), *RENDER_SIZE)

    def _open(self) -> World:
        """The world; RuntimeError once `close` closed it (Gymnasium leaves a closed environment's
        behaviour open: this one says so, rather than failing on None)."""
        if self.world is None:
            raise RuntimeError("the environment is closed")
        return self.world

    def close(self) -> None:
        """Close the world (again is allowed, as Gymnasium asks)."""
        if self.world is not None:
            self.world.close()
            self.world = None

    # -- building actions --------------------------------------------------------------
    def make_action(self, step: int | str, **settings: float | str) -> dict:
        """An action of `action_space`: the ground action by index or text (``"push(cover, loc_a)"``),
        its controller parameters given in `settings` (the action's units, or a choice's name)
        and the rest at their defaults."""
        index = self._by_text.get(step) if isinstance(step, str) else step
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(self.ground_actions):
            raise ValueError(f"{step!r} is not a ground action of this environment (see env.ground_actions)")
        name = self.ground_actions[index].name
        unknown = sorted(set(settings) - {s.name for s in self.model.action(name).controller.params})
        if unknown:
            raise ValueError(f"{name} has no controller parameter {', '.join(unknown)}")
        params = {}
        for a in self.model.actions:
            if a.parameterisable:
                values = {**a.controller.defaults(), **(settings if a.name == name else {})}
                params[a.name] = {s.name: _encode(s, values[s.name]) for s in a.controller.params}
        action = {"action": index, "params": params}
        self._decode(action)
        return action

    def _decode(self, action) -> tuple[int, dict[str, float | str]]:
        """The ground action's index and its settings in the action's units; ValueError naming
        the part of `action` that is not in `action_space`."""
        problem = _outside(self.action_space, action, "action")
        if problem:
            raise ValueError(f"not an action of this environment: {problem} (env.make_action builds one)")
        index = int(action["action"])
        ctrl = self.model.action(self.ground_actions[index].name).controller
        given = action["params"].get(self.ground_actions[index].name, {})
        return index, {s.name: _decode_value(s, given[s.name]) for s in ctrl.params}

    # -- observation ---------------------------------------------------------------------
    def _bodies(self) -> Mapping:
        return self._open().snapshot().bodies if self.poses else {}

    def _observation(self, atoms: frozenset[Fact], bodies: Mapping) -> dict[str, np.ndarray]:
        unknown = atoms - self._known
        if unknown:  # the World contract: objects() shows every entity present
            raise RuntimeError(f"the world observed {', '.join(sorted(map(fact_text, unknown)))}, over objects "
                               f"it did not show when the environment was built")
        obs: dict[str, np.ndarray] = {"atoms": np.array([f in atoms for f in self.atoms], dtype=np.int8)}
        if self.poses:
            obs["poses"] = np.array([bodies[n].pos if n in bodies else (0.0, 0.0, 0.0) for n in self.entities],
                                    dtype=np.float32).reshape(len(self.entities), 3)
            obs["present"] = np.array([n in bodies for n in self.entities], dtype=np.int8)
        return obs

    def _info(self, atoms: frozenset[Fact]) -> dict[str, Any]:
        return {"atoms": sorted(map(fact_text, atoms)), "unmet_goal": list(effects_met(self.model.problem.goal, atoms)),
                "episode_sim_s": self._episode_sim_s, "action_mask": self._mask(atoms)}


def _novelty(model: Model, novelty: str | None, original: bool) -> str | None:
    if original:
        if novelty is not None:
            raise ValueError(f"original=True is the world without a novelty; it cannot also be `{novelty}`")
        return None
    if novelty is None:
        return model.default_novelty()
    return model.check_novelty(novelty)


def _world_options(backend: str, rules) -> dict:
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r} (backends: {', '.join(sorted(BACKENDS))})")
    return world_options(backend, rules)


def _tuples(model: Model, objects: dict[str, str], params: tuple[Param, ...]):
    """Every tuple of `objects` that fits `params`' types, in product order of the sorted names."""
    return itertools.product(*([o for o, t in objects.items() if model.is_subtype(t, p.type)] for p in params))


def _spec_space(spec: ParamSpec) -> spaces.Space:
    if spec.kind == "discrete":
        return spaces.Discrete(len(spec.choices))
    return spaces.Box(np.float64(spec.lower), np.float64(spec.upper), shape=(), dtype=np.float64)


def _encode(spec: ParamSpec, value: float | str):
    if spec.kind == "discrete":
        if value not in spec.choices:
            raise ValueError(f"{spec.name} = {value!r} is not one of {', '.join(spec.choices)}")
        return spec.choices.index(value)
    if isinstance(value, str):
        unit = f" {spec.unit}" if spec.unit else ""
        raise ValueError(f"{spec.name} is a number in [{spec.lower:g}, {spec.upper:g}]{unit}, not {value!r}")
    return np.array(value, dtype=np.float64)


def _decode_value(spec: ParamSpec, value) -> float | str:
    return spec.choices[int(value)] if spec.kind == "discrete" else float(value)


def _outside(space: spaces.Space, value, path: str) -> str | None:
    """Where `value` leaves `space` (a path such as ``action.params.push.rate``), or None."""
    if isinstance(space, spaces.Dict):
        if not isinstance(value, Mapping) or set(value) != set(space.keys()):
            keys = sorted(value) if isinstance(value, Mapping) else type(value).__name__
            return f"{path} must be a dict with keys {sorted(space.keys())}, not {keys}"
        return next((p for k in space.keys() if (p := _outside(space[k], value[k], f"{path}.{k}"))), None)
    # a plain number is a scalar of a Box (contains() would warn about casting it)
    number = isinstance(space, spaces.Box) and isinstance(value, (int, float)) and not isinstance(value, bool)
    inside = space.contains(np.asarray(value, dtype=space.dtype) if number else value)
    shown = value.item() if isinstance(value, np.ndarray) and value.shape == () else value
    return None if inside else f"{path} = {shown!r} is not in {space}"


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="cpsdsl.gym:CPSEnv", max_episode_steps=MAX_STEPS)
