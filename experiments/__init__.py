"""Runnable work: the `pepper-imitate` CLI, the teaching loop, paper experiments and grid search."""
