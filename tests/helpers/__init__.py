"""Helpers shared by the tests (small data, runs, a headless browser, crash points)."""
