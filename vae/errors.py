"""The learner's exceptions: one base class, and a subclass only where callers catch it by name."""

from __future__ import annotations


class VaeError(ValueError):
    """Bad input to the learner (data, configuration, checkpoint, label) or a diverged update; the message names
    the file or field and the value."""


class ConfigError(VaeError):
    """A configuration field has an invalid value; the message names the source, the field and the value."""
