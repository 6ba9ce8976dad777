"""Where a learned action came from, and how it is named: one format, written and read here.

The knowledge base writes both into the learned domain (a variant's name,
`push_rate_76_5`, and its `; learned: parent=push param=rate value=76.5 ...`
comment) and into controllers.yaml; `pddl.diff` reads them back from any
PDDL file.  Keeping writer and reader together means a change of format
cannot leave one of them behind.  A leaf module: it imports nothing of the project.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Mapping

COMMENT_PREFIX = "learned:"
PREDICATE_PREFIX = "learned_"  # a predicate the learner added (cps/lessons.py writes it, pddl.diff names it)
MODES = ("focused", "defocused", "motion")
_COMMENT = re.compile(r"^learned:\s*(.*)$")
_WHOLE = re.compile(r"-?[0-9]+")
_NUMBER = re.compile(r"-?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


@dataclass(frozen=True)
class Provenance:
    """A learned action's origin: its parent action, the parameters varied (in the
    order they were varied) and their values, the incubation mode, the episode and seed."""

    parent: str
    params: tuple[str, ...]
    values: tuple[str, ...]  # as `format_value` writes them
    mode: str  # "focused" | "defocused" | "motion" (a new controller shaped by a search)
    episode: int | None = None
    seed: int | None = None

    def pairs(self) -> tuple[tuple[str, str], ...]:
        """The `key=value` form of the comment and of controllers.yaml, in a fixed order."""
        out = [("parent", self.parent), ("param", "+".join(self.params)), ("value", "+".join(self.values)),
               ("mode", self.mode)]
        out += [(k, str(v)) for k, v in (("episode", self.episode), ("seed", self.seed)) if v is not None]
        return tuple(out)

    def comment(self) -> str:
        """One `;` line of the learned domain."""
        return f"{COMMENT_PREFIX} " + " ".join(f"{key}={value}" for key, value in self.pairs())

    @classmethod
    def from_pairs(cls, pairs: Mapping[str, str]) -> "Provenance":
        """Read back what `pairs` wrote; ValueError saying what is wrong."""
        unknown = set(pairs) - {"parent", "param", "value", "mode", "episode", "seed"}
        missing = [k for k in ("parent", "param", "value", "mode") if k not in pairs]
        if unknown or missing:
            raise ValueError(f"provenance has {'unknown keys ' + ', '.join(sorted(unknown)) if unknown else ''}"
                             f"{'; ' if unknown and missing else ''}"
                             f"{'no ' + ', '.join(missing) if missing else ''}")
        params, values = tuple(pairs["param"].split("+")), tuple(pairs["value"].split("+"))
        if len(params) != len(values) or not all(params):
            raise ValueError(f"provenance varies {pairs['param']!r} but gives values {pairs['value']!r}")
        if pairs["mode"] not in MODES:
            raise ValueError(f"provenance mode must be one of {', '.join(MODES)}, not {pairs['mode']!r}")
        whole = {}
        for k in ("episode", "seed"):
            if k in pairs:
                if not _WHOLE.fullmatch(pairs[k]):
                    raise ValueError(f"provenance {k} must be a whole number, not {pairs[k]!r}")
                whole[k] = int(pairs[k])
        return cls(pairs["parent"], params, values, pairs["mode"], whole.get("episode"), whole.get("seed"))


def parse_comment(line: str) -> dict[str, str]:
    """The `key=value` pairs of a `learned: ...` comment line, or {} for any other line."""
    m = _COMMENT.match(line.strip())
    if not m:
        return {}
    return dict(kv.split("=", 1) for kv in m.group(1).split() if "=" in kv)


def typed(pairs: Mapping[str, str]) -> dict[str, Any]:
    """`pairs` as a reader hands them on: the files keep every value as text (the `; learned:`
    line, controllers.yaml), a reader gives numbers as numbers.  `episode` and `seed` become
    ints, each value a float (a discrete choice's value is a name, and stays one); several varied
    parameters give a list of names and a list of values, as a trace's `variant` record does.
    A value that does not read as its kind (a hand-written file's) stays the text it was."""
    out: dict[str, Any] = dict(pairs)
    for k in ("episode", "seed"):
        if k in out and _WHOLE.fullmatch(out[k]):
            out[k] = int(out[k])
    if "param" in out and "value" in out:
        params, values = out["param"].split("+"), out["value"].split("+")
        if len(params) == len(values):
            numbers = [float(v) if _NUMBER.fullmatch(v) else v for v in values]
            out["param"], out["value"] = (params[0], numbers[0]) if len(params) == 1 else (params, numbers)
    return out


def format_value(v: float | str) -> str:
    """A setting as provenance writes it: 76.5, 0.1067, 1 (at most four decimals)."""
    return v if isinstance(v, str) else f"{v:.4f}".rstrip("0").rstrip(".")


def _value_word(v: float | str) -> str:
    return v if isinstance(v, str) else format_value(v).replace("-", "m").replace(".", "_")


def variant_name(parent: str, settings: dict[str, float | str], varied: tuple[str, ...],
                 suffix: tuple[str, ...] = ()) -> str:
    """A PDDL-legal name from the parent and the varied settings: push_rate_76_5,
    then the suffix (the entities or types it was specialised to): push_rate_1_r_btn."""
    parts = [parent]
    for p in varied:
        parts += [p, _value_word(settings[p])]
    return "_".join(parts + list(suffix))


def named_after(name: str, parent: str) -> bool:
    """Does `name` follow the variant-name rule for `parent`: `<parent>_<param>_<value>[_<more>]`
    with a numeric value (so `pick_up` is not taken for a variant of `pick`)?  For
    domains without provenance comments."""
    return name != parent and name.startswith(parent) and _VARIANT_TAIL.fullmatch(name, len(parent)) is not None


# what follows the parent's name in a variant's (one pattern: a fresh one per pair of
# names overflowed re's cache, and diffing 1,000 actions took minutes)
_VARIANT_TAIL = re.compile(r"_[a-z][a-z0-9_\-]*?_(?:m|neg|-)?[0-9][0-9_]*(?:_[a-z][a-z0-9_\-]*)?")
