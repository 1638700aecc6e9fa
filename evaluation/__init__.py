"""Metrics and reports: sample accuracy, class success, robustness, diversity, safety, forgetting."""
