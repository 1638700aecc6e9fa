"""The one reader of every YAML file the project reads (learner configs, grid and reproduce specs, class specs).

What a person can share is read as plain data only: no aliases or anchors (a few hundred bytes of nested aliases
expand to gigabytes), no tags, mapping keys that are strings (each once), at most `MAX_DEPTH` levels of nesting, and
at most `MAX_YAML_BYTES` bytes. Every refusal is one `YamlFileError` naming the file and the line.
``1e-3`` (no dot, a string in YAML 1.1) is read as a float.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml
from yaml.events import AliasEvent, CollectionStartEvent, NodeEvent, ScalarEvent

from pepper_sim.errors import PepperSimError
from pepper_sim.files.bounded_read import read_bounded_text

MAX_YAML_BYTES = 256 * 1024  # a config or a class spec is a few kB
MAX_DEPTH = 32  # a grid spec nests five levels, a class spec four
_STR = "tag:yaml.org,2002:str"


class YamlFileError(PepperSimError):
    """A YAML file is malformed or uses a refused feature; the message names the file and the line."""


class _Refused(Exception):
    """Raised inside the loader; `read_yaml` turns it into a YamlFileError with the file's name."""

    def __init__(self, mark: Any, text: str) -> None:
        super().__init__(f"line {mark.line + 1}: {text}")


class _PlainLoader(yaml.SafeLoader):
    """SafeLoader without aliases, anchors and tags, with depth and key checks."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, AliasEvent):
            raise _Refused(event.start_mark, f"alias *{event.anchor} refused (aliases are not accepted)")
        if isinstance(event, NodeEvent) and event.anchor is not None:
            raise _Refused(event.start_mark, f"anchor &{event.anchor} refused (anchors are not accepted)")
        if isinstance(event, ScalarEvent | CollectionStartEvent) and event.tag is not None:
            raise _Refused(event.start_mark, f"tag {event.tag[:60]!r} refused (tags are not accepted)")
        if isinstance(event, CollectionStartEvent):
            self._depth += 1
            if self._depth > MAX_DEPTH:
                raise _Refused(event.start_mark, f"nested more than {MAX_DEPTH} levels deep")
        try:
            return super().compose_node(parent, index)
        finally:
            if isinstance(event, CollectionStartEvent):
                self._depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
        seen: set[str] = set()
        for key_node, _ in node.value:
            if key_node.tag != _STR or not isinstance(key_node.value, str):
                raise _Refused(key_node.start_mark, f"mapping key {str(key_node.value)[:40]!r} must be a string")
            if key_node.value in seen:
                raise _Refused(key_node.start_mark, f"mapping key {key_node.value[:40]!r} repeated")
            seen.add(key_node.value)
        return super().construct_mapping(node, deep)


_PlainLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _flow_depth(text: str) -> tuple[int, int]:
    """The deepest nesting of ``[`` and ``{`` outside quotes and comments, and the line where it is reached.

    Checked before parsing: PyYAML's scanner takes time quadratic in this depth."""
    depth = deepest = line = where = 0
    quote = None
    comment = False
    for char in text:
        if char == "\n":
            line += 1
            comment = False
        elif comment:
            continue
        elif quote is not None:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char == "#":
            comment = True
        elif char in "[{":
            depth += 1
            if depth > deepest:
                deepest, where = depth, line
        elif char in "]}":
            depth -= 1
    return deepest, where


def read_yaml(path: str | os.PathLike[str], what: str = "YAML file", max_bytes: int = MAX_YAML_BYTES) -> Any:
    """The plain data of the YAML file ``path`` (None for an empty file); `YamlFileError` naming file and line."""
    path = Path(path)
    return parse_yaml(read_bounded_text(path, max_bytes, what), str(path))


def parse_yaml(text: str, source: str) -> Any:
    """The plain data of the YAML document ``text`` (bounded by the caller), under the same rules as `read_yaml`;
    errors are `YamlFileError`s that start with ``source``."""
    depth, line = _flow_depth(text)
    if depth > MAX_DEPTH:
        raise YamlFileError(f"{source}: line {line + 1}: nested more than {MAX_DEPTH} levels deep")
    loader = None
    try:
        loader = _PlainLoader(text)  # its reader refuses control characters here
        return loader.get_single_data()
    except _Refused as exc:
        raise YamlFileError(f"{source}: {exc}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise YamlFileError(f"{source}: {where}not valid YAML ({exc.problem or exc.context})") from None
    except (yaml.YAMLError, ValueError, RecursionError) as exc:  # e.g. an integer of more than 4300 digits
        detail = " ".join(str(exc).split())[:100]
        raise YamlFileError(f"{source}: not valid YAML ({type(exc).__name__}: {detail})") from None
    finally:
        if loader is not None:
            loader.dispose()
