"""The written simulator interface: what every world backend provides the agent.

A backend builds a world from a *world* model (`Model.world(novelty)`: the
novelty already applied; a world never looks at novelty or scenario names) and
offers exactly the `World` protocol below.  The agent, the sweep and the bench
use nothing else, so a backend is one module that implements it plus one line
in `BACKENDS`.

The contract, beyond the signatures:

* `snapshot()` returns a `ground.Snapshot` (poses, boxes, contacts, supports,
  joints, what the camera sees) and raises `ground.WorldDiverged` when the world
  is no longer physical (`ground.check_physical`); `observe()` is the
  predicate groundings evaluated on it by a `ground.Observer`, whose latch
  memory the backend feeds while a skill runs (a button pressed for a moment).
* `execute()` runs a skill with the settings `controller_values` resolves:
  the action's defaults, the settings given, the world's controller novelties,
  in SI units.  A controller failure is `SkillResult(ok=False)`, never an
  exception.  `sim_time` counts every simulated second, restoring does not
  rewind it.
* `save()` returns an opaque token; `restore(token)` is exact (the same
  actions afterwards give the same observations), latch memory and the
  episode's start poses included; `discard(token)` frees it; `reset()` starts
  a new episode from time zero.
* `pack(token)` is the token as bytes, and `unpack(data)` a token of this world
  from another world's bytes (the same model and options): restoring it here is
  as exact as restoring the original there.  Parallel rollouts (`cps.pool`) hand
  the failure context to worker processes this way.  `pack` may leave the world
  in the token's state.
* `objects()` is what the world shows the agent of its objects: name -> type
  of every entity present and every location.
* `describe()` names the world for reports: its `backend`, the `engine` that
  decides outcomes (and its version), and for the symbolic backend its rules
  (`rules_file`, `rules_sha256`), so no figure is shown without its world.
* `scores(facts)` says how far each atom is from holding now (`ground.Score`:
  a margin >= 0 exactly when `observe()` has it, the relation or measure that
  decides it and its measured value): what a search reads to tell "closer" from
  "no change" where the atoms alone say only "missing".
"""

from __future__ import annotations

import ctypes
import importlib
import os
import pickle
import sys
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from .catalog import UNITS
from .diagnostics import InputError
from .ground import Observer, Score, Snapshot, check_physical
from .model import Action, Fact, Model


@dataclass(frozen=True)
class SkillResult:
    ok: bool
    sim_s: float
    message: str = ""


@runtime_checkable
class World(Protocol):
    """A world an agent acts in (see the module docstring for the contract)."""

    sim_time: float

    def snapshot(self) -> Snapshot: ...

    def observe(self) -> frozenset[Fact]: ...

    def objects(self) -> dict[str, str]: ...

    def scores(self, facts) -> dict[Fact, Score]: ...

    def describe(self) -> dict[str, str]: ...

    def execute(self, action: Action, args: tuple[str, ...], settings: dict[str, float | str]) -> SkillResult: ...

    def save(self) -> Any: ...

    def restore(self, token: Any) -> None: ...

    def discard(self, token: Any) -> None: ...

    def pack(self, token: Any) -> bytes: ...

    def unpack(self, data: bytes) -> Any: ...

    def reset(self) -> None: ...

    def close(self) -> None: ...


class Observed:
    """What every backend shares (a base class, not part of the interface): observation is
    the groundings evaluated on the backend's `perceive()`, which is checked physical first."""

    model: Model
    observer: Observer
    WINDOW = False  # `gui=True` opens a window (PyBullet's)

    @classmethod
    def options(cls, backend: str, rules=None, gui: bool = False) -> dict[str, Any]:
        """The constructor options for declared outcome `rules` and a `gui` window; ValueError
        where this backend takes neither.  A backend that reads rules overrides it (symbolic)."""
        if rules is not None:
            raise ValueError(f"rules declare outcomes for the symbolic backend, not {backend}")
        if gui and not cls.WINDOW:
            raise ValueError(f"a window needs the pybullet backend (the {backend} world has nothing to show)")
        return {"gui": True} if gui else {}

    def pack(self, token: Any) -> bytes:
        """A saved state as bytes, for a worker's world of the same model (cps.pool): a token
        that is plain data (the symbolic world's, MuJoCo's arrays) pickles as it is."""
        return pickle.dumps(token)

    def unpack(self, data: bytes) -> Any:
        return pickle.loads(data)

    def execute(self, action: Action, args: tuple[str, ...], settings: dict[str, float | str]) -> SkillResult:
        """Run the action's skill: the prologue is every backend's (the values in SI with the
        world's controller novelties, the roles bound to the step's arguments), the rest is the
        backend's `run_skill`, as Scenic's base Simulation owns the loop and backends implement hooks."""
        values = controller_values(self.model, action, settings)
        return self.run_skill(action.controller.skill, roles(action, args), values)

    def run_skill(self, skill: str, bound: dict[str, str], values: dict[str, float | str]) -> SkillResult:
        """The backend's hook: `skill` of `catalog.SKILLS` on the `bound` roles with SI `values`."""
        raise NotImplementedError

    def perceive(self) -> Snapshot:
        raise NotImplementedError

    def snapshot(self) -> Snapshot:
        """What perception reports now; WorldDiverged if the world is no longer physical."""
        snap = self.perceive()
        check_physical(snap)
        return snap

    def observe(self) -> frozenset[Fact]:
        """Every ground atom that holds now (latched memory persists within the episode)."""
        return self.observer.observe(self.snapshot())

    def objects(self) -> dict[str, str]:
        return present_objects(self.model, self.snapshot())

    def scores(self, facts) -> dict[Fact, Score]:
        """Each atom's margin now; read after `observe()`, whose latch memory it uses."""
        snap = self.snapshot()
        return {f: self.observer.score(snap, f) for f in facts}


# name -> "module:class" (imported on first use: `symbolic` must not load pybullet)
BACKENDS: dict[str, str] = {
    "pybullet": "cpsdsl.sim.world:PyBulletWorld",
    "symbolic": "cpsdsl.symbolic.world:SymbolicWorld",
    "mujoco": "cpsdsl.mujoco.world:MuJoCoWorld",  # an extra: pip install 'cpsdsl[mujoco]'
}
DEFAULT_BACKEND = "pybullet"


def open_world(backend: str, model: Model, **options) -> World:
    """A world of `model` from the backend registered as `backend` (KeyError for an unknown one);
    `options` go to its constructor (`gui` for pybullet, `rules` for symbolic)."""
    return backend_class(backend)(model, **options)


def world_options(backend: str, rules=None, gui: bool = False) -> dict[str, Any]:
    """The constructor options of `backend` for declared outcome `rules` (a YAML file or
    `Rule`s; symbolic only) and a `gui` window (pybullet only); ValueError for a mismatch.
    The CLI, the Python API and the Gymnasium environment all build worlds through it; each
    backend says what it takes (`Observed.options`), so this module imports none of them."""
    return backend_class(backend).options(backend, rules, gui)


def backend_class(backend: str):
    """The world class registered as `backend`, imported without a build banner
    (pybullet prints one; stdout must carry exactly the summary under --json); InputError
    naming the extra to install when the backend's engine is missing."""
    module, cls = BACKENDS[backend].split(":")
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            try:
                world_class = getattr(importlib.import_module(module), cls)
            except ModuleNotFoundError as e:
                if not e.name or e.name.startswith("cpsdsl"):
                    raise
                raise InputError(f"the {backend} backend needs the {e.name} package: "
                                 f"pip install 'cpsdsl[{backend}]'") from None
            ctypes.CDLL(None).fflush(None)  # a banner sits in C's stdio buffer until flushed
    finally:
        for fd, copy in zip((1, 2), saved):
            os.dup2(copy, fd)
            os.close(copy)
    return world_class


def check_skills(backend: str, skills: dict) -> None:
    """Called by every backend when it is imported (as Scenic checks its simulators): a backend
    implements exactly the skills of `catalog.SKILLS`, so a scenario that checks runs on any."""
    from .catalog import SKILLS

    missing, extra = sorted(set(SKILLS) - set(skills)), sorted(set(skills) - set(SKILLS))
    if missing or extra:
        raise ImportError(f"the {backend} backend's skills differ from catalog.SKILLS: "
                          f"missing {missing or 'none'}, unknown {extra or 'none'}")


def controller_values(model: Model, action: Action, settings: dict[str, float | str]) -> dict[str, float | str]:
    """The settings a skill runs with, in SI: the action's defaults overridden by
    `settings` (the action's units), then the world's controller novelties (a
    weakened controller still cannot leave its declared range)."""
    ctrl = action.controller
    values = {**ctrl.defaults(), **settings}
    for ch in model.controller_changes:
        if ch.action == action.name and ch.param in values:
            spec = ctrl.spec(ch.param)
            scaled = values[ch.param] * ch.value if ch.scale else ch.value
            values[ch.param] = min(max(scaled, spec.lower), spec.upper)
    return {name: _to_si(v, ctrl.spec(name).unit) for name, v in values.items()}


def roles(action: Action, args: tuple[str, ...]) -> dict[str, str]:
    """The skill's roles bound to the step's arguments (e.g. target -> cover)."""
    names = [par.name for par in action.params]
    return {role: args[names.index(param)] for role, param in action.controller.roles}


def present_objects(model: Model, snap: Snapshot) -> dict[str, str]:
    """Name -> type of the entities a snapshot shows and of every location."""
    return {n: t for n, t in model.objects().items() if n in snap.bodies or n in snap.locations}


def _to_si(value: float | str, unit: str | None) -> float | str:
    if isinstance(value, str) or unit is None:
        return value
    return value * UNITS[unit][0]
