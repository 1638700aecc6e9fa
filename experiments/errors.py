"""The experiments package's exception: bad settings, run folders, grid specs or export requests."""

from __future__ import annotations


class ExperimentError(ValueError):
    """A run, grid or export request cannot go on; the message names the file or field and the value."""
