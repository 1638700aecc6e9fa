"""The demonstration cache: what the synthetic demonstrator rendered comes back identical, keyed by its inputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from experiments.run import cache
from experiments.run.sources import SyntheticDemos


def _source(tmp_path: Path, name: str, seed: int = 0) -> SyntheticDemos:
    return SyntheticDemos(seed, ("wave",), reference_demos=2, heldout_demos=1, run_dir=tmp_path / name)


def _same(a, b) -> bool:
    return (np.array_equal(a.angles_deg, b.angles_deg) and np.array_equal(a.lengths, b.lengths)
            and np.array_equal(a.arm_up, b.arm_up) and list(a.split) == list(b.split))


def test_a_second_run_reads_what_the_first_rendered(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    first = _source(tmp_path, "a").judge_motions()
    assert len(list((tmp_path / "cache" / "judge").glob("*.npz"))) == 1

    def never() -> None:
        raise AssertionError("the demonstrator ran although the cache holds the batch")

    again = _source(tmp_path, "b")
    monkeypatch.setattr(again, "_judge_batch", never)
    assert _same(first, again.judge_motions())
    # another seed is another entry, and other demonstrations
    other = _source(tmp_path, "c", seed=1).judge_motions()
    assert len(list((tmp_path / "cache" / "judge").glob("*.npz"))) == 2
    assert not np.array_equal(first.angles_deg, other.angles_deg)


def test_stream_demonstrations_are_cached_per_index(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    fresh = [_source(tmp_path, "a").demo("wave", i) for i in range(2)]
    cached = [_source(tmp_path, "b").demo("wave", i) for i in range(2)]
    assert len(list((tmp_path / "cache" / "demos").glob("*.npz"))) == 2
    assert all(np.array_equal(f.angles_deg, c.angles_deg) for f, c in zip(fresh, cached, strict=True))
    assert not np.array_equal(fresh[0].angles_deg, fresh[1].angles_deg)


def test_off_and_damaged_entries_recompute(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           caplog: pytest.LogCaptureFixture) -> None:
    monkeypatch.setenv(cache.ENV, "off")
    assert cache.cache_dir() is None
    reference = _source(tmp_path, "a").judge_motions()
    assert not (tmp_path / "cache").exists()
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    _source(tmp_path, "b").judge_motions()
    (entry,) = (tmp_path / "cache" / "judge").glob("*.npz")
    entry.write_bytes(entry.read_bytes()[:100])  # a truncated file, as a full disk or a kill might leave
    assert _same(reference, _source(tmp_path, "c").judge_motions())
    assert "unreadable cache entry" in caplog.text


def test_the_key_names_the_demonstrators_code(monkeypatch: pytest.MonkeyPatch) -> None:
    version = cache.demonstrator_version()
    assert len(version) == 64 and version == cache.demonstrator_version()
    monkeypatch.setenv("MUJOCO_GL", "osmesa")  # another renderer may draw other pixels
    cache.demonstrator_version.cache_clear()
    try:
        assert cache.demonstrator_version() != version
    finally:
        monkeypatch.undo()
        cache.demonstrator_version.cache_clear()


def test_a_users_spec_edited_under_its_label_is_performed_anew(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                                              ) -> None:
    import yaml

    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    folder = tmp_path / "specs"
    folder.mkdir()
    doc = {"label": "mine", "joints": {"LShoulderRoll": {"keyframes": [[0, 10], [1, 60]]},
                                       "LElbowRoll": {"keyframes": [[0, -5], [1, -5]]},
                                       "RShoulderRoll": {"keyframes": [[0, -10], [1, -10]]},
                                       "RElbowRoll": {"keyframes": [[0, 5], [1, 5]]}}}
    (folder / "mine.yaml").write_text(yaml.safe_dump(doc))

    def source(name: str) -> SyntheticDemos:
        return SyntheticDemos(0, ("mine",), 2, 1, tmp_path / name, specs=str(folder))

    first = source("a").demo("mine", 0)
    assert np.array_equal(first.angles_deg, source("b").demo("mine", 0).angles_deg)  # the same spec: the same demo
    doc["joints"]["LShoulderRoll"]["keyframes"] = [[0, 10], [1, 80]]
    (folder / "mine.yaml").write_text(yaml.safe_dump(doc))
    edited = source("c").demo("mine", 0)
    assert edited.angles_deg[0, int(edited.lengths[0]) - 1, 0] > first.angles_deg[0, int(first.lengths[0]) - 1, 0] + 10
