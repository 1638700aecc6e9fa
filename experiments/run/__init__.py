"""The session loop shared by `teach` and `train`: config, sources, judge, state, outputs, videos."""
