"""Files and formats: motion files, importers, bounded and atomic I/O, labels, pose to angles (imports `errors`)."""
