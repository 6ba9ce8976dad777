"""What `pddl.diff` reports: plain frozen dataclasses, apart from the comparison.

They live in their own module, which imports nothing, so that `cpsdsl.diff`'s return type
resolves (`typing.get_type_hints`) without loading the PDDL parser and printer the comparison
needs; `pddl.diff` re-exports them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Entry:
    """One difference: `kind` is added, removed or changed (then `new` is the second file's form)."""

    kind: str
    text: str
    new: str | None = None
    part: str | None = None  # parameters / precondition / effect, inside a changed action
    details: tuple["Entry", ...] = ()

    def as_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind, "text": self.text}
        if self.new is not None:
            out["new"] = self.new
        if self.part is not None:
            out["part"] = self.part
        if self.details:
            out["details"] = [d.as_json() for d in self.details]
        return out


@dataclass(frozen=True)
class Variant:
    """A learned action, its parent, whether it was added / removed / changed, and how it differs from the parent."""

    name: str
    parent: str
    kind: str
    summary: str
    provenance: dict[str, Any] = field(default_factory=dict)
    details: tuple[Entry, ...] = ()

    def as_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "parent": self.parent, "kind": self.kind, "summary": self.summary, "provenance": self.provenance}
        if self.details:
            out["details"] = [d.as_json() for d in self.details]
        return out


@dataclass(frozen=True)
class Report:
    """Two domains or two problems compared: the differences by category, the learned variants."""

    kind: str  # "domain" | "problem"
    a: str
    b: str
    categories: dict[str, tuple[Entry, ...]]  # in display order
    variants: tuple[Variant, ...]
    texts: tuple[str, str]  # canonical texts, the second aligned to the first's names

    @property
    def equal(self) -> bool:
        return not self.variants and not any(self.categories.values())
