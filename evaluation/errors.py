"""The evaluation package's exception: bad features, intervals, learning-curve rows or plot requests."""

from __future__ import annotations


class EvaluationError(ValueError):
    """Bad input to a metric, an interval set, a curve file or a plot; the message names the file or field and the
    value."""
