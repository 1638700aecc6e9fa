"""Grid search over learner settings: spec, trials, backends (local pool, Ray Tune), results tables."""
