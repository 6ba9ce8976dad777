"""Strict YAML input: what every YAML file cpsdsl reads goes through (`io.load_yaml`).

A leaf module, imported only when a YAML file is read, so that `import cpsdsl`
does not load PyYAML."""

from __future__ import annotations

import yaml


class SafeNoAliasLoader(yaml.SafeLoader):
    """YAML without anchors and aliases (and, as SafeLoader, no Python tags): cpsdsl
    never writes them, and an alias bomb expands a file of a few hundred bytes into
    gigabytes.  Refused where the alias stands, before anything is expanded.  A key
    given twice in one mapping is refused at the second one: PyYAML would keep the last
    silently, so a second `push:` replaced the first and the run solved another world."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, "aliases are not allowed", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:  # an unhashable key: SafeLoader's own error says so
                    break
                if first is not key_node:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first at line {first.start_mark.line + 1}; "
                                    "give each key once)", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def load(text: str):
    """The plain data of YAML `text`, read with `SafeNoAliasLoader`; yaml.YAMLError (`line L,
    column C: what`) for anything else, too deep nesting included (not a RecursionError)."""
    loader = SafeNoAliasLoader(text)
    try:
        return loader.get_single_data()  # safe: a SafeLoader, no aliases
    except RecursionError:
        raise yaml.YAMLError("nested too deeply") from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise yaml.YAMLError(where + " ".join(x for x in (e.context, e.problem) if x)) from None
    finally:
        loader.dispose()

