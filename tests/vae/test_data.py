"""Learner data: normalisation, padded batches with masks, the seeded task-incremental stream."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from pepper_sim.files.importers import load_icdl2022
from vae.data import DemoStream, denormalize, make_batch, normalize
from vae.errors import VaeError


def test_normalize_is_degrees_over_180_and_inverts() -> None:
    deg = np.array([[-180.0, -90.0, 0.0, 180.0]])
    x = normalize(deg)
    assert x.dtype == np.float32 and x.tolist() == [[-1.0, -0.5, 0.0, 1.0]]
    np.testing.assert_allclose(denormalize(torch.from_numpy(x)), deg)


@pytest.mark.parametrize("bad", [[[np.nan, 0, 0, 0]], [[0, 181.0, 0, 0]], [[0, 0, -np.inf, 0]]])
def test_normalize_refuses_bad_angles(bad: list) -> None:
    with pytest.raises(VaeError, match="angles_deg"):
        normalize(np.asarray(bad))


def test_real_dataset_normalises_into_unit_range(icdl_dir: Path) -> None:
    m = load_icdl2022(icdl_dir)
    x = normalize(m.angles_deg)
    assert np.abs(x).max() <= 1.0 and np.abs(x).max() > 0.75


def test_make_batch_pads_masks_and_keeps_values() -> None:
    rng = np.random.default_rng(0)
    seqs = [rng.uniform(-1, 1, (n, 4)) for n in (3, 7, 5)]
    b = make_batch(seqs, [2, 0, 1])
    assert b["x"].shape == (3, 7, 4) and b["x"].dtype == torch.float32
    assert b["y"].tolist() == [2, 0, 1] and b["y"].dtype == torch.long
    assert b["lengths"].tolist() == [3, 7, 5] and b["lengths"].dtype == torch.long
    assert b["mask"].dtype == torch.bool and b["mask"].sum(dim=1).tolist() == [3, 7, 5]
    for i, s in enumerate(seqs):
        np.testing.assert_allclose(b["x"][i, : len(s)].numpy(), s, rtol=1e-6)
        assert not b["mask"][i, len(s):].any() and (b["x"][i, len(s):] == 0).all()


@pytest.mark.parametrize(("seqs", "labels", "field"), [
    ([], [], "sequences"),
    ([np.zeros((3, 4))], [0, 1], "labels"),
    ([np.zeros((3, 3))], [0], "sequences"),
    ([np.zeros((0, 4))], [0], "sequences"),
    ([np.full((3, 4), np.nan)], [0], "sequences"),
    ([np.zeros((3, 4))], [-1], "labels"),
])
def test_make_batch_refuses_bad_input(seqs: list, labels: list, field: str) -> None:
    with pytest.raises(VaeError, match=field):
        make_batch(seqs, labels)


def _toy(n_per_class: int = 5) -> tuple[list[np.ndarray], list[str]]:
    labels = [c for _ in range(n_per_class) for c in ("wave", "fly", "dance")]
    return [np.full((4, 4), i / 100) for i in range(len(labels))], labels


def test_stream_is_task_incremental_and_seeded() -> None:
    seqs, labels = _toy()
    s = DemoStream(seqs, labels, seed=3, class_order=["fly", "dance", "wave"])
    demos = list(s)
    assert [d.label for d in demos] == ["fly"] * 5 + ["dance"] * 5 + ["wave"] * 5
    assert sorted(d.index for d in demos) == list(range(15)) and s.classes == ["fly", "dance", "wave"]
    assert all(np.allclose(d.sequence, seqs[d.index]) for d in demos)
    assert DemoStream(seqs, labels, seed=3, class_order=["fly", "dance", "wave"]).order == s.order
    orders = {tuple(DemoStream(seqs, labels, seed=k).order) for k in range(5)}
    assert len(orders) > 1


def test_stream_default_class_order_per_class_and_explicit_order() -> None:
    seqs, labels = _toy()
    assert DemoStream(seqs, labels).classes == ["wave", "fly", "dance"]
    assert len(DemoStream(seqs, labels, per_class=2)) == 6
    assert DemoStream(seqs, labels, order=[4, 0, 4]).order == [4, 0, 4]
    with pytest.raises(VaeError, match="order"):
        DemoStream(seqs, labels, order=[99])
    with pytest.raises(VaeError, match="class_order"):
        DemoStream(seqs, labels, class_order=["jump"])


def test_stream_from_the_padded_dataset(icdl_dir: Path) -> None:
    m = load_icdl2022(icdl_dir).where(split="train")
    s = DemoStream.from_padded(normalize(m.angles_deg), m.lengths, m.labels.tolist(), seed=0)
    demos = list(s)
    assert len(demos) == 60 and [len(d.sequence) for d in demos] == [int(m.lengths[d.index]) for d in demos]
    batch = make_batch([d.sequence for d in demos[:5]], [0] * 5)
    assert batch["mask"].sum().item() == sum(len(d.sequence) for d in demos[:5])
