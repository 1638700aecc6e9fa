"""The transformer VAE: shapes, masking, class table growth, phase alignment and the config's rules."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from tests.helpers.learner_data import SMALL_MODEL, demos
from vae.config import ConfigError, ModelConfig
from vae.data import make_batch
from vae.errors import VaeError
from vae.model import SequenceVAE, misfit, sinusoidal_encoding


def _model(**changes) -> SequenceVAE:
    torch.manual_seed(0)
    return SequenceVAE(dataclasses.replace(SMALL_MODEL, **changes), n_classes=2).eval()


def _batch(rows=(0, 1, 0)) -> dict[str, torch.Tensor]:
    seqs = demos(0, len(rows))
    seqs[1] = seqs[1][:20]
    return make_batch(seqs, list(rows))


@pytest.mark.parametrize("time_encoding", ["absolute", "relative"])
def test_forward_shapes_and_padding_zeroed(time_encoding: str) -> None:
    model = _model(time_encoding=time_encoding, class_statistics=True)
    batch = _batch()
    out = model(batch, k_samples=3)
    assert out["mu"].shape == (3, 4) and out["logvar"].shape == (3, 4)
    assert out["recon"].shape == (3, 3, batch["x"].shape[1], 4)
    assert torch.all(out["recon"][:, ~batch["mask"]] == 0)


def test_padding_values_do_not_change_the_posterior() -> None:
    model = _model()
    batch = _batch()
    mu, logvar = model.encode(batch["x"], batch["mask"])
    dirty = batch["x"].clone()
    dirty[~batch["mask"]] = 5.0
    mu2, logvar2 = model.encode(dirty, batch["mask"])
    torch.testing.assert_close(mu, mu2)
    torch.testing.assert_close(logvar, logvar2)


def test_a_sequence_decodes_the_same_alone_or_padded_in_a_batch() -> None:
    model = _model()
    batch = _batch()
    z = torch.randn(3, 4)
    full = model.decode(z, batch["y"], batch["mask"])
    alone = model.decode(z[1:2], batch["y"][1:2], batch["mask"][1:2, :20])
    torch.testing.assert_close(full[1:2, :20], alone, atol=1e-5, rtol=1e-5)


def test_decoder_depends_on_the_class_bias_and_on_z() -> None:
    model = _model(class_statistics=False, centered_output=False)  # the paper's decoder (random output layer)
    with torch.no_grad():
        model.class_bias[1].normal_()
    mask = torch.ones(2, 30, dtype=torch.bool)
    z = torch.zeros(2, 4)
    out = model.decode(z, torch.tensor([0, 1]), mask)
    assert not torch.allclose(out[0], out[1])
    other = model.decode(torch.ones(2, 4), torch.tensor([0, 1]), mask)
    assert not torch.allclose(out, other)


def test_class_table_grows_and_keeps_old_rows() -> None:
    model = _model()
    with torch.no_grad():
        model.class_bias[0].fill_(0.5)
    before = [p.detach().clone() for p in model.class_bias]
    model.add_class()
    assert model.n_classes == 3 and model.class_bias[2].shape == (model.cfg.d_model,)
    for old, p in zip(before, model.class_bias, strict=False):
        torch.testing.assert_close(old, p.detach())
    assert model.stat_mean.shape == (3, 4)
    with pytest.raises(VaeError, match="class table"):
        model.decode(torch.zeros(1, 4), torch.tensor([3]), torch.ones(1, 5, dtype=torch.bool))


def test_a_shift_moves_the_decoder_positions_and_align_recovers_it() -> None:
    model = _model(class_statistics=False, centered_output=False, phase_frames=6.0)
    mask = torch.ones(2, 20, dtype=torch.bool)
    shifted = model.positional(mask, torch.tensor([[0.0], [2.0]]))
    expected = sinusoidal_encoding(torch.arange(20) * 1.5 + 2.0, model.cfg.d_model)  # relative: 30 / 20 per frame
    torch.testing.assert_close(shifted[1], expected)
    torch.testing.assert_close(shifted[0], model.positional(mask)[0])
    with torch.no_grad():
        model.out.weight.normal_()  # a template that varies over the frames
        y = torch.tensor([0, 1, 0])
        mask = torch.ones(3, 24, dtype=torch.bool)
        truth = torch.tensor([3.5, -4.0, 0.0])
        x = model.decode(torch.zeros(3, 4), y, mask, shift=truth)
        assert model.align(x, y, mask).tolist() == [0.0, 0.0, 0.0]  # a class's first demo anchors its phase at 0
        model.record_phase(0, torch.tensor([0.0]))
        model.record_phase(1, torch.tensor([0.0]))
        torch.testing.assert_close(model.align(x, y, mask), truth)  # coarse 2-frame grid, then 0.5 steps
        assert not torch.allclose(x[0], model.decode(torch.zeros(1, 4), y[:1], mask[:1])[0])


def _raise_and_hold(amplitude: float, shift: float = 0.0, frames: int = 30) -> np.ndarray:
    """(frames, 4): both shoulders raised from frame 3 + shift over 8 frames and held, the elbows still."""
    up = np.clip((np.arange(frames) - 3.0 - shift) / 8.0, 0.0, 1.0)
    return np.stack([0.05 + amplitude * up, np.full(frames, -0.03), -0.05 - amplitude * up,
                     np.full(frames, 0.03)], axis=1).astype(np.float32)


def test_the_affine_fit_reads_a_smaller_raise_as_amplitude_where_the_plain_fit_reads_it_as_timing() -> None:
    shifts = np.arange(-4.0, 4.5, 0.5)
    templates = torch.tensor(np.stack([_raise_and_hold(0.9, -s) for s in shifts]))[None]  # (1, C, T, 4)
    demo = torch.tensor(_raise_and_hold(0.7))[None, None]  # same timing as shift 0, a lower raise and hold
    scale, valid = torch.full((1, 1, 1, 4), 0.3), torch.ones(1, 1, 30, 1, dtype=torch.bool)
    plain = misfit(templates, demo, scale, valid, affine=False)
    fitted = misfit(templates, demo, scale, valid, affine=True)
    assert shifts[int(plain.argmin())] != 0.0  # the plain fit moves the template to shrink its hold
    assert shifts[int(fitted.argmin())] == 0.0 and float(fitted.min()) < 1e-4 * float(plain.min())


def test_the_affine_fit_recovers_the_shift_of_a_rescaled_and_offset_template() -> None:
    model = _model(class_statistics=False, centered_output=False, phase_frames=6.0, phase_fit="affine")
    with torch.no_grad():
        model.out.weight.normal_()  # a template that varies over the frames
        y, mask = torch.tensor([0, 1, 0]), torch.ones(3, 24, dtype=torch.bool)
        truth = torch.tensor([3.5, -4.0, 0.0])
        x = model.decode(torch.zeros(3, 4), y, mask, shift=truth)
        x = x * torch.tensor([0.5, 1.6, 1.0])[:, None, None] + torch.tensor([0.3, -0.2, 0.1])[:, None, None]
        model.record_phase(0, torch.tensor([0.0]))
        model.record_phase(1, torch.tensor([0.0]))
        torch.testing.assert_close(model.align(x, y, mask), truth)


def test_phase_moments_grow_with_the_table_and_weigh_recent_shifts_more() -> None:
    model = _model()
    assert model.phase_moments.shape == (2, 3) and model.phase_distribution(1) == (0.0, 0.0)
    model.record_phase(1, torch.tensor([1.0, 3.0]))
    assert model.phase_distribution(1) == pytest.approx((2.0, 1.0))
    model.record_phase(1, torch.tensor([10.0]))  # the two older shifts now weigh 0.8 each
    mean, sd = model.phase_distribution(1)
    assert mean == pytest.approx((0.8 * 4 + 10) / 2.6) and sd > 3
    model.add_class()
    assert model.phase_moments.shape == (3, 3) and model.phase_distribution(0) == (0.0, 0.0)


def test_pose_moments_exist_only_with_a_pose_spread_and_grow_with_the_table() -> None:
    assert not hasattr(_model(), "pose_moments")  # the paper's model: nothing new in its checkpoints
    model = _model(pose_spread=1.0)
    assert model.pose_moments.shape == (2, 3, 4)
    x = torch.zeros(2, 5, 4)
    x[0, :3], x[1] = 0.1, 0.3  # mean poses 0.1 (3 valid frames) and 0.3
    model.record_pose(1, x, torch.tensor([[True] * 3 + [False] * 2, [True] * 5]))
    np.testing.assert_allclose(model.pose_moments[1].numpy(), [[2] * 4, [0.4] * 4, [0.1] * 4], rtol=1e-6)
    model.add_class()
    assert model.pose_moments.shape == (3, 3, 4) and not model.pose_moments[2].any()


def test_vary_pose_tops_the_samples_spread_of_mean_poses_up_to_the_demonstrations() -> None:
    model = _model(pose_spread=1.0)
    rng = np.random.default_rng(0)
    poses = torch.as_tensor(rng.normal(0.0, 0.05, (400, 1, 4)), dtype=torch.float32)
    model.record_pose(0, torch.zeros(400, 6, 4) + poses, torch.ones(400, 6, dtype=torch.bool))
    mask = torch.ones(300, 6, dtype=torch.bool)
    mask[:, 4:] = torch.arange(300)[:, None] % 2 == 0  # some shorter samples: their padding stays zero
    still = torch.zeros(300, 6, 4)
    still[..., 1] = torch.linspace(-0.1, 0.1, 6)  # one angle moves: its pattern is kept
    torch.manual_seed(1)
    varied = model.vary_pose(still, 0, mask, 1.0, still, mask)
    moved = model.mean_poses(varied, mask)
    assert moved.std(0).numpy() == pytest.approx([0.05] * 4, rel=0.15)  # the decoder's own spread was 0
    np.testing.assert_allclose((varied - moved[:, None])[..., 1][mask], (still - model.mean_poses(still, mask)[:, None])
                               [..., 1][mask], atol=1e-6)
    assert not varied[~mask].any()
    spread = (still + torch.as_tensor(rng.normal(0.0, 0.07, (300, 1, 4)), dtype=torch.float32)) * mask[..., None]
    assert torch.equal(model.vary_pose(spread, 0, mask, 1.0, spread, mask), spread)  # as varied as the person already
    assert torch.equal(model.vary_pose(still, 0, mask, 0.0, still, mask), still * mask[..., None])


def test_class_statistics_set_the_decoded_mean_pose() -> None:
    model = _model()  # zero-initialised output layer and z offset: output = class mean pose
    mean = torch.tensor([0.1, -0.2, 0.3, -0.4])
    model.set_statistics(1, mean, torch.full((4,), 0.1), mean, torch.ones(4))
    out = model.decode(torch.randn(2, 4), torch.tensor([1, 1]), torch.ones(2, 7, dtype=torch.bool))
    torch.testing.assert_close(out, mean.expand(2, 7, 4))


def test_centered_output_keeps_the_class_mean_whatever_the_pattern() -> None:
    model = _model()
    with torch.no_grad():
        model.out.weight.normal_()
        model.out.bias.fill_(3.0)
    mean = torch.tensor([0.1, -0.2, 0.3, -0.4])
    model.set_statistics(0, mean, torch.full((4,), 0.1), mean, torch.ones(4))
    mask = torch.arange(9)[None, :] < torch.tensor([[9], [6]])
    out = model.decode(torch.randn(2, 4), torch.tensor([0, 0]), mask)
    torch.testing.assert_close(out[0].mean(0), mean)
    torch.testing.assert_close(out[1, :6].mean(0), mean)
    assert out[0].std(0).min() > 0.01  # the pattern itself is kept


def test_sinusoidal_encoding_matches_the_formula() -> None:
    pe = sinusoidal_encoding(torch.arange(50), 16).numpy()
    pos, i = 7, 3
    assert np.isclose(pe[pos, 2 * i], np.sin(pos / 10000 ** (2 * i / 16)), atol=1e-6)
    assert np.isclose(pe[pos, 2 * i + 1], np.cos(pos / 10000 ** (2 * i / 16)), atol=1e-6)
    frac = sinusoidal_encoding(torch.tensor([7.0]), 16).numpy()
    np.testing.assert_allclose(frac[0], pe[7], atol=1e-6)


@pytest.mark.parametrize("field,value", [("heads", 3), ("activation", "tanh"), ("dropout", 1.5), ("d_model", 0),
                                         ("latent_dim", -1), ("time_encoding", "x"), ("norm_first", 1),
                                         ("layers", True), ("min_scale", 0.0), ("class_bias_init", -1.0),
                                         ("phase_frames", float("inf"))])
def test_model_config_rejects_bad_values(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        ModelConfig(**{field: value})


def test_centered_output_needs_class_statistics() -> None:
    with pytest.raises(ConfigError, match=r"centered_output.*class_statistics"):
        ModelConfig(class_statistics=False)
    ModelConfig(class_statistics=False, centered_output=False)


def _copy_attention(dst, src) -> None:
    dst.qkv.weight.data.copy_(src.in_proj_weight)
    dst.qkv.bias.data.copy_(src.in_proj_bias)
    dst.out.weight.data.copy_(src.out_proj.weight)
    dst.out.bias.data.copy_(src.out_proj.bias)


def _copy_block(dst, src, cross: bool) -> None:
    _copy_attention(dst.self_attn, src.self_attn)
    if cross:
        _copy_attention(dst.cross_attn, src.multihead_attn)
    for mine, theirs in ((dst.ff.fc1, src.linear1), (dst.ff.fc2, src.linear2)):
        mine.load_state_dict(theirs.state_dict())
    norms = [src.norm1, src.norm2, src.norm3] if cross else [src.norm1, src.norm2]
    for mine, theirs in zip(dst.norms, norms, strict=True):
        mine.load_state_dict(theirs.state_dict())


@pytest.mark.parametrize("norm_first", [True, False])
@pytest.mark.parametrize("memory_len", [1, 3])  # 1: the one-key cross-attention shortcut
def test_lean_layers_compute_what_torch_transformer_layers_compute(norm_first: bool, memory_len: int) -> None:
    from torch import nn

    from vae.layers import Block

    torch.manual_seed(0)
    x, memory = torch.randn(2, 9, 16), torch.randn(2, memory_len, 16)
    valid = torch.arange(9)[None, :] < torch.tensor([[9], [5]])
    args = {"d_model": 16, "heads": 4, "ff_size": 32, "dropout": 0.0, "activation": "gelu", "norm_first": norm_first}
    enc_ref = nn.TransformerEncoderLayer(16, 4, 32, 0.0, "gelu", batch_first=True, norm_first=norm_first).eval()
    enc = Block(cross=False, **args).eval()
    _copy_block(enc, enc_ref, cross=False)
    expected = enc_ref(x, src_key_padding_mask=~valid)
    torch.testing.assert_close(enc(x, valid)[valid], expected[valid], atol=1e-5, rtol=1e-5)
    dec_ref = nn.TransformerDecoderLayer(16, 4, 32, 0.0, "gelu", batch_first=True, norm_first=norm_first).eval()
    dec = Block(cross=True, **args).eval()
    _copy_block(dec, dec_ref, cross=True)
    expected = dec_ref(x, memory, tgt_key_padding_mask=~valid)
    torch.testing.assert_close(dec(x, valid, memory)[valid], expected[valid], atol=1e-5, rtol=1e-5)


def test_forward_reuses_a_batch_constants_only_for_the_same_batch() -> None:
    model = _model()
    first, second = _batch((0, 1, 0)), _batch((1, 1, 0))
    second["mask"][2, 25:] = False
    second["x"][2, 25:] = 0.0
    torch.manual_seed(1)
    model(first, 2)  # fills the cache with the first batch
    torch.manual_seed(2)
    cached = model(second, 2)["recon"]
    model._batch_cache = None
    torch.manual_seed(2)
    fresh = model(second, 2)["recon"]
    torch.testing.assert_close(cached, fresh, atol=0.0, rtol=0.0)
    assert (cached[:, 2, 25:] == 0).all()  # the second batch's own mask was used
