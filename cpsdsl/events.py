"""The loop's one event vocabulary: a frozen dataclass per kind of event, emitted once.

The agent makes each event once (`Agent._event`); its subscribers are the trace (which
writes `record()` of every `TRACED` kind as one trace.jsonl line), the live view, the
recorder that cuts clips, and the API's `on_event`.  `rundir` reads trace.jsonl back into
the same classes (`from_record`), and takes the field tables it checks records against
from them, so a kind or field exists in one place only.  docs/api.md and
docs/run-directory.md list the kinds; tests hold both lists to `KINDS`.

A field's annotation is its type as written in the trace (rundir's `RECORD_TYPES` maps each
to docs/run-directory.md's words); `optional()` marks a field that older traces lack, or
that is written only sometimes.  This module is a leaf: it imports
nothing else of cpsdsl.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar, Union

Value = Union[float, str]  # a controller parameter's value: a number, or a string (a colour, a mode)


def optional(*, omitted: bool = False) -> Any:
    """A field older traces may lack (None when read from one); `omitted`: written only when not None.
    Its annotation is the type it is written with."""
    return field(default=None, metadata={"optional": True, "omitted": omitted})


@dataclass(frozen=True, kw_only=True)
class Event:
    """One happening of the loop.  `line` and `raw` are set on events read back from a
    trace.jsonl (their line, from 1, and the record as written; 0 and {} on an emitted one);
    they are not fields of the record."""

    KIND: ClassVar[str] = ""
    TRACED: ClassVar[bool] = True  # written to trace.jsonl; False: heard live only (the view, on_event)

    line: int = field(default=0, compare=False, repr=False)  # 0: emitted, not read back
    raw: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def type(self) -> str:
        return self.KIND or self.raw.get("type", "")

    def fields(self) -> dict[str, Any]:
        """The event's fields and their values (what `record` writes, unrounded)."""
        return {f.name: getattr(self, f.name) for f in record_fields(type(self))}

    def record(self) -> dict[str, Any]:
        """The trace.jsonl record: `type` and every field, less the `omitted` ones that are None."""
        return {"type": self.KIND, **{f.name: getattr(self, f.name) for f in record_fields(type(self))
                                      if not (f.metadata.get("omitted") and getattr(self, f.name) is None)}}

    @classmethod
    def from_record(cls, record: dict[str, Any], line: int = 0) -> Event:
        """The event of a (checked) trace record; a kind this cpsdsl does not know is an `Other`."""
        kind = KINDS.get(record.get("type", ""))
        if kind is None:
            return Other(line=line, raw=record)
        names = {f.name for f in record_fields(kind)}
        return kind(line=line, raw=record, **{k: v for k, v in record.items() if k in names})

    def get(self, name: str, default: Any = None) -> Any:
        """A field by name, or `default` when this kind has none (or, read back, the record lacks it)."""
        if name in {f.name for f in record_fields(type(self))}:
            return getattr(self, name)
        return self.raw.get(name, default)

    def __getitem__(self, name: str) -> Any:
        if name in {f.name for f in record_fields(type(self))}:
            return getattr(self, name)
        if name in self.raw:
            return self.raw[name]
        raise KeyError(f"`{self.type}` events have no field `{name}`")

    def __getattr__(self, name: str) -> Any:
        """`episode` and `incubation` of a kind without them (None: `end` has no episode), or a
        field of a newer cpsdsl's record, read back."""
        if name in ("episode", "incubation"):
            return None
        raw = self.__dict__.get("raw")  # absent while unpickling or copying: no recursion
        if raw is None or name.startswith("__") or name not in raw:
            raise AttributeError(f"`{(raw or {}).get('type', self.KIND) or '?'}` events have no field `{name}`")
        return raw[name]


def record_fields(kind: type[Event]) -> tuple[dataclasses.Field, ...]:
    """The fields a kind writes to the trace (not `line` and `raw`); worked out once per kind,
    since every record written and every field read back asks."""
    if kind not in _RECORD_FIELDS:
        _RECORD_FIELDS[kind] = tuple(f for f in dataclasses.fields(kind) if f.name not in ("line", "raw"))
    return _RECORD_FIELDS[kind]


_RECORD_FIELDS: dict[type[Event], tuple[dataclasses.Field, ...]] = {}


@dataclass(frozen=True, kw_only=True)
class Other(Event):
    """A record of a kind this cpsdsl does not know (a newer one wrote it): kept as read."""


# ---- episodes and their steps ----------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Episode(Event):
    """An episode's plan was found (`plan`), with the learned action it was made to include
    (`forced`, Ψ), or the planner failed (`plan` None, `error` its message)."""

    KIND = "episode"
    episode: int
    plan: list[str] | None
    forced: str | None = optional()  # a planner error's record had none before it was written always
    error: str = optional(omitted=True)


@dataclass(frozen=True, kw_only=True)
class Unplannable(Event):
    """A learned action no plan could include (tried as Ψ before the episode's plan)."""

    KIND = "unplannable"
    episode: int
    action: str


@dataclass(frozen=True, kw_only=True)
class Action(Event):
    """A plan step was executed and judged: what was observed, what was expected and missing,
    how far each missing effect was from holding (`margins`), the controller's message."""

    KIND = "action"
    episode: int
    index: int
    name: str
    args: list[str]
    params: dict
    sim_s: float
    observed_adds: list[str]
    observed_deletes: list[str]
    missing: list[str]
    margins: list[dict] = optional()
    unexpected_adds: list[str]
    unexpected_deletes: list[str]
    verdict: str
    message: str

    @property
    def step(self) -> str:
        return f"{self.name}({', '.join(self.args)})"

    @property
    def ok(self) -> bool:
        return self.verdict == "ok"


@dataclass(frozen=True, kw_only=True)
class Failure(Event):
    """The episode failed; `step` is a_f."""

    KIND = "failure"
    TRACED = False
    episode: int
    step: str


@dataclass(frozen=True, kw_only=True)
class Progress(Event):
    """The whole run so far against its budgets (`learned`: learned actions known; `sim_s`:
    simulated seconds spent, look-aheads included): as an episode starts and fails, after each
    step and each variant."""

    KIND = "progress"
    TRACED = False
    episode: int
    max_episodes: int
    noe: int
    learned: int
    sim_s: float
    max_sim_s: float


# ---- incubation ----------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Incubation(Event):
    """A failure was diagnosed: a new incubation, or one that comes back (`resumed`)."""

    KIND = "incubation"
    episode: int
    incubation: int
    failure: str
    action: str
    args: list[str]
    missing: list[str]
    resumed: bool


@dataclass(frozen=True, kw_only=True)
class Blame(Event):
    """A later failure checked against an earlier discovery of its plan (the informed strategy's
    `rest` part): the plan run again from before the discovery's step (`step`), with it left out;
    `blamed` when the failing step then works, and the incubation that found it (`found_by`) resumes."""

    KIND = "blame"
    episode: int
    incubation: int
    failure: str
    discovery: str
    step: int
    found_by: int
    blamed: bool
    reason: str


@dataclass(frozen=True, kw_only=True)
class AEPList(Event):
    """A list of action-parameter pairs to babble (`focused` or `defocused`, round 1, 2, ...)."""

    KIND = "aep_list"
    episode: int
    incubation: int
    mode: str
    round: int
    aeps: list[str]


@dataclass(frozen=True, kw_only=True)
class AEP(Event):
    """Babbling one AEP starts, with its values, from the failure context of an episode's step."""

    KIND = "aep"
    episode: int
    incubation: int
    aep: str
    mode: str
    values: list
    context_episode: int = optional()
    context_step: int = optional()

    @property
    def n(self) -> int:
        return len(self.values)


@dataclass(frozen=True, kw_only=True)
class Refine(Event):
    """A window between grid values is searched finer: the AEP's next values."""

    KIND = "refine"
    episode: int
    incubation: int
    aep: str
    values: list


@dataclass(frozen=True, kw_only=True)
class Babble(Event):
    """A variant of `action` is about to run: the world is back in the failure context (a
    recording starts its clip here); with --jobs N a worker has run it already, and it is
    heard as its result is read."""

    KIND = "babble"
    TRACED = False
    episode: int
    aep: str
    action: str
    param: tuple[str, ...]
    value: Any


@dataclass(frozen=True, kw_only=True)
class Variant(Event):
    """One variant ran from the failure context, and was accepted or rejected (`verdict`)."""

    KIND = "variant"
    episode: int
    incubation: int
    aep: str
    param: str | list[str]
    value: Value | list[Value]
    sim_s: float
    missing: list[str]
    margins: list[dict] = optional()
    novel_adds: list[str]
    novel_deletes: list[str]
    controller: str
    verdict: str

    @property
    def accepted(self) -> bool:
        return self.verdict == "accepted"


@dataclass(frozen=True, kw_only=True)
class Learned(Event):
    """An accepted variant (or a found motion) became a new action of the knowledge base."""

    KIND = "learned"
    episode: int
    incubation: int
    action: str
    mode: str
    params: list[str]
    pre: list[str]
    eff: list[str]
    settings: dict


@dataclass(frozen=True, kw_only=True)
class LookAhead(Event):
    """The rest of the failed plan, run on from a discovery's outcome: where it failed next."""

    KIND = "look_ahead"
    episode: int
    incubation: int
    action: str
    failed_at: int | None
    missing: list[str]
    margins: list[dict] = optional()


@dataclass(frozen=True, kw_only=True)
class SearchEnd(Event):
    """A search says why it ended (a motion search, or an incubation whose margins never moved), or
    why a motion search resumes."""

    KIND = "search_end"
    episode: int
    incubation: int
    aep: str
    tried: int
    reason: str


@dataclass(frozen=True, kw_only=True)
class Resolved(Event):
    """An episode got past the incubation's failing action, `by` these learned actions."""

    KIND = "resolved"
    episode: int
    incubation: int
    failure: str
    by: list[str]


@dataclass(frozen=True, kw_only=True)
class Revised(Event):
    """A defocused discovery (`because`) taught the failing action a precondition, or a learned
    action of the knowledge that failed in this world was limited there (`because`: `failed here: STEP`)."""

    KIND = "revised"
    episode: int
    incubation: int
    action: str
    precondition: str
    because: str


@dataclass(frozen=True, kw_only=True)
class Conditioned(Event):
    """A focused variant learned where it applies: a precondition drawn from its contexts."""

    KIND = "conditioned"
    episode: int
    incubation: int
    action: str
    precondition: str
    parent: str


@dataclass(frozen=True, kw_only=True)
class End(Event):
    """The run ended, solved or not, and why."""

    KIND = "end"
    solved: bool
    reason: str
    episodes: int
    noe: int


KINDS: dict[str, type[Event]] = {k.KIND: k for k in (
    Episode, Unplannable, Action, Failure, Progress, Incubation, Blame, AEPList, AEP, Refine, Babble, Variant, Learned,
    LookAhead, SearchEnd, Resolved, Revised, Conditioned, End)}
TRACED: dict[str, type[Event]] = {name: k for name, k in KINDS.items() if k.TRACED}
