"""The one rule for class labels: they name files and folders, so they are short lowercase ASCII names."""

from __future__ import annotations

import re

from pepper_sim.errors import PepperSimError

LABEL_RULE = "[a-z][a-z0-9_-]{0,31}"
_LABEL = re.compile(LABEL_RULE, re.ASCII)


def is_label(label: object) -> bool:
    """Whether ``label`` is a str that matches ``LABEL_RULE`` exactly (no newline, no non-ASCII digit)."""
    return isinstance(label, str) and _LABEL.fullmatch(label) is not None


def check_label(label: object, source: str, field: str = "label") -> str:
    """Return ``label`` if it follows the rule, else raise PepperSimError naming ``source`` and ``field``."""
    if not is_label(label):
        raise PepperSimError(f"{source}: field '{field}': {label!r} is not a valid label (ASCII {LABEL_RULE})")
    return label
