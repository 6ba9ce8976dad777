"""The PyBullet backend of `cpsdsl.world.World`: one PyBullet client, its clock,
observation and skills.

Built from a *world* model (`Model.world(novelty)`: the novelty already
applied -- the world never looks at novelty or scenario names).  The clock
`sim_time` counts every simulated second stepped; settling the scene before
time zero is not counted, and restoring a saved state does not rewind it.

While a skill runs the observer is fed a snapshot every OBSERVE_EVERY steps,
so `latched` predicates catch transient events (a button pressed for a
moment).  `save`/`restore` are exact: the PyBullet state, the motor
commands, the observer's latch memory and the episode-start poses travel
together in the token.  A step leaves a multibody's link frames (what
`getAABB` and `getLinkState` of a link read) one step behind its joints,
where `restoreState` puts them at the joints; so after every step the world
brings them up to the joints, and a state reached by stepping is seen as the
same state restored (else a tab's box differs by its speed x dt, a pull aims
a hair apart, and a variant replayed from its context runs otherwise).
"""

from __future__ import annotations

import os
import pickle
import tempfile
from dataclasses import dataclass
from typing import Callable

import pybullet as p

from ..ground import Observer, Snapshot, WorldDiverged
from ..model import Model
from ..world import Observed, SkillResult
from . import scene as scene_mod
from .perceive import Perception
from .robot import Arm
from .skills import SKILLS, Context, SkillFailure

SETTLE_S = 1.0  # the scene settles this long before time zero (not counted)
OBSERVE_EVERY = 8  # steps between latch observations during a skill (1/30 s; a press lasts ~0.5 s)
SKILL_BUDGET_S = 120.0  # simulated seconds a skill (or the way home after it) may take; the slowest push takes ~35
SKILL_BUDGET_STEPS = round(SKILL_BUDGET_S * scene_mod.STEPS_PER_S)


@dataclass(frozen=True)
class Token:
    """A saved world: physics state, motor commands, latch memory, episode start."""

    state: int
    commands: tuple
    latched: frozenset
    start: tuple


class Stepped(Observed):
    """What a world stepped by a physics engine does the same whichever engine steps it (PyBullet's,
    MuJoCo's: `cpsdsl.mujoco`): the clock, a skill's budget, the latch feed, running a skill and
    going home after it.  A subclass builds `model`, `arm` and `perception`, calls `_start_clock`
    before settling and `_time_zero` after, and calls `_tick` after every physics step."""

    arm: Arm  # the subclass's, on its engine

    def _step(self) -> None:
        """One step of the subclass's engine (then `_tick`)."""
        raise NotImplementedError

    def save(self) -> Token:
        raise NotImplementedError

    def restore(self, token: Token) -> None:
        raise NotImplementedError

    def _start_clock(self) -> None:
        self.sim_time = 0.0
        self._steps = 0
        self._feeding = False
        self._skill_steps = 0  # steps into the running skill: the latch feed's phase, the same on every replay
        self._budget = 0  # steps left to the running skill or way home; 0 = no skill running
        self._hook: Callable[[], None] | None = None  # `watch`

    def _time_zero(self, perception) -> None:
        """The settled scene is time zero: perception, latch memory, the start poses, the first save."""
        self.perception = perception
        self.observer = Observer(self.model)
        self._start = {n: b.pos for n, b in self.perception.bodies().items()}
        self.snapshot()  # WorldDiverged here: the scene is not physical before any action
        self._zero = self.save()

    # -- clock -----------------------------------------------------------------
    def watch(self, hook: Callable[[], None] | None) -> None:
        """Call `hook()` after every physics step from now on (a recorder taking its frames);
        None stops it.  The arm is handed the plain step back, so an unwatched world pays nothing."""
        self._hook = hook
        self.arm.step = self._step if hook is None else self._watched_step

    def _watched_step(self) -> None:
        self._step()
        self._hook()

    def _tick(self) -> None:
        """After a physics step: the clock, the skill's budget and the latch feed."""
        self._steps += 1
        self._skill_steps += 1
        self.sim_time = self._steps * scene_mod.TIME_STEP
        if self._budget:
            self._budget -= 1
            if not self._budget:
                raise SkillFailure(f"the skill ran past its budget of {SKILL_BUDGET_S:g} simulated seconds")
        if self._feeding and self._skill_steps % OBSERVE_EVERY == 0 and self.observer.feeding:
            self.observer.feed(self.snapshot())

    # -- the agent's interface ---------------------------------------------------
    def perceive(self) -> Snapshot:
        return self.perception.snapshot(self._start)

    def run_skill(self, skill: str, bound: dict[str, str], values: dict[str, float | str]) -> SkillResult:
        """Step the skill's motions (latch memory fed, within the step budget), then go home."""
        s0 = self._steps
        self._feeding = True
        self._skill_steps = 0
        diverged = False
        self._budget = SKILL_BUDGET_STEPS
        try:
            SKILLS[skill](Context(self.arm, self.perception), bound, values)
            message, ok = "", True
        except SkillFailure as e:
            message, ok = str(e), False
        except WorldDiverged as e:  # seen by the latch feed mid-skill: no point going home
            message, ok, diverged = str(e), False, True
        self._budget = SKILL_BUDGET_STEPS
        try:
            if not diverged:
                self.arm.go_home(self.perception.table_top)
        except (SkillFailure, WorldDiverged) as e:
            message, ok = str(e), False
        finally:
            self._feeding = False
            self._budget = 0
        # from the step count, not the clock: the same rollout in a worker whose clock reads otherwise
        # (cps.pool) gives the same float to the last bit
        return SkillResult(ok, (self._steps - s0) * scene_mod.TIME_STEP, message)

    # -- episodes ------------------------------------------------------------------
    def _token(self, state) -> Token:
        """The engine's saved `state` with what the world keeps beside it."""
        return Token(state, self.arm.command_state(), frozenset(self.observer.latched), tuple(self._start.items()))

    def _recall(self, token: Token) -> None:
        """What the world keeps beside the engine's state, back as `token` saved it."""
        self.arm.restore_commands(token.commands)
        self.observer.latched.clear()
        self.observer.latched.update(token.latched)
        self._start = dict(token.start)

    def reset(self) -> None:
        """A new episode from time zero: latch memory cleared, start = time-zero poses."""
        self.restore(self._zero)


class PyBulletWorld(Stepped):
    """A scene in its own PyBullet client, with a clock, perception and skills."""

    WINDOW = True

    def __init__(self, model: Model, gui: bool = False):
        self.model = model
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        p.setGravity(0, 0, -scene_mod.GRAVITY, physicsClientId=self.client)
        p.setTimeStep(scene_mod.TIME_STEP, physicsClientId=self.client)
        # contact pairs in a fixed order: a restored state then replays exactly as the original did
        p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=self.client)
        self.scene = scene_mod.build(model, self.client)
        self._start_clock()
        self.arm = Arm(self.client, self.scene.robot, self.scene.robot_base, self._step, model.robot)
        self.arm.set_home()
        # bodies with links (mechanisms, jointed assets): their frames are brought up to date after each step
        self._linked = tuple(b for b in self.scene.bodies.values() if p.getNumJoints(b, physicsClientId=self.client))
        for _ in range(round(SETTLE_S * scene_mod.STEPS_PER_S)):
            self.scene.apply_joint_forces()
            self.scene.apply_surfaces()
            p.stepSimulation(physicsClientId=self.client)
        self._link_frames()
        self._time_zero(Perception(model, self.scene))

    def _step(self) -> None:
        self.scene.apply_joint_forces()
        self.scene.apply_surfaces()
        p.stepSimulation(physicsClientId=self.client)
        self._link_frames()
        self._tick()

    def _link_frames(self) -> None:
        """Every linked body's link frames at its joints, as `restoreState` leaves them (forward
        kinematics of one link computes the whole body's; physics does not read them)."""
        for body in self._linked:
            p.getLinkState(body, 0, computeForwardKinematics=True, physicsClientId=self.client)

    # -- the agent's interface -----------------------------------------------------
    def describe(self) -> dict[str, str]:
        """Contact physics, and which PyBullet computed it."""
        from importlib.metadata import version

        return {"backend": "pybullet", "engine": f"PyBullet {version('pybullet')} contact physics, "
                                                   f"time step 1/{round(1 / scene_mod.TIME_STEP)} s"}

    # -- episodes ------------------------------------------------------------------
    def save(self) -> Token:
        """An exact snapshot of the world (the clock is not part of it)."""
        return self._token(p.saveState(physicsClientId=self.client))

    def restore(self, token: Token) -> None:
        """Back to a saved world, latch memory and episode start included."""
        p.restoreState(stateId=token.state, physicsClientId=self.client)
        self._recall(token)

    def discard(self, token: Token) -> None:
        """Free a saved state that will not be restored again."""
        p.removeState(token.state, physicsClientId=self.client)

    def pack(self, token: Token) -> bytes:
        """The token as bytes: a state id lives in this client only, so the physics goes through a
        `.bullet` file (`saveBullet` of the world restored to the token; it is left there), which
        `restoreState(fileName=...)` reads back exactly in a client with the same scene."""
        p.restoreState(stateId=token.state, physicsClientId=self.client)
        with tempfile.TemporaryDirectory(prefix="cpsdsl-state-") as folder:
            path = os.path.join(folder, "state.bullet")
            p.saveBullet(path, physicsClientId=self.client)
            with open(path, "rb") as f:
                physics = f.read()
        return pickle.dumps((physics, token.commands, token.latched, token.start))

    def unpack(self, data: bytes) -> Token:
        """A token of this world from another's `pack` (same model): its state saved here."""
        physics, commands, latched, start = pickle.loads(data)
        with tempfile.TemporaryDirectory(prefix="cpsdsl-state-") as folder:
            path = os.path.join(folder, "state.bullet")
            with open(path, "wb") as f:
                f.write(physics)
            p.restoreState(fileName=path, physicsClientId=self.client)
        return Token(p.saveState(physicsClientId=self.client), commands, latched, start)

    def close(self) -> None:
        self.arm.close()
        p.disconnect(self.client)

