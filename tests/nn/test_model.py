"""The network, its loss, checkpoints and tiled ensemble inference."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from sssbathy.errors import DataFileError
from sssbathy.nn.checkpoint import load_checkpoint, save_checkpoint, sha256_of
from sssbathy.nn.infer import LAPLACE_STD, predict_side, window_starts
from sssbathy.nn.inputs import IN_CHANNELS
from sssbathy.nn.model import Architecture, DepthFCN, InstanceNorm, laplace_nll, wide_conv

TINY = Architecture(width=4, blocks=2)
META = {"bins": 64, "window_pings": 32}


def test_shapes_and_positive_scale() -> None:
    model = DepthFCN(TINY)
    mean, scale = model(torch.randn(2, IN_CHANNELS, 32, 64))
    assert mean.shape == scale.shape == (2, 1, 32, 64)
    assert (scale > 0).all()


def test_paper_architecture_layers() -> None:
    model = DepthFCN(Architecture())
    assert len(model.down) == 3 and len(model.blocks) == 7
    assert sum(isinstance(m, torch.nn.ConvTranspose2d) for m in model.up) == 2
    assert sum(isinstance(m, torch.nn.InstanceNorm2d) for m in model.down.modules()) == 3


def test_instance_norm_is_torchs_with_the_same_parameters() -> None:
    torch.manual_seed(3)
    ours, torchs = InstanceNorm(6, affine=True), torch.nn.InstanceNorm2d(6, affine=True)
    with torch.no_grad():
        torchs.weight.normal_()
        torchs.bias.normal_()
    ours.load_state_dict(torchs.state_dict())  # a checkpoint of nn.InstanceNorm2d loads as it is
    x = torch.randn(3, 6, 20, 30) * 5 + 2
    assert torch.allclose(ours(x), torchs(x), atol=1e-5)


@pytest.mark.parametrize(("cin", "cout", "kernel", "stride", "mode"), [(5, 8, 7, 1, "reflect"), (8, 2, 7, 1, "reflect"),
                                                                       (4, 6, 3, 2, "zeros")])
def test_wide_conv_is_the_convolution(cin: int, cout: int, kernel: int, stride: int, mode: str) -> None:
    torch.manual_seed(4)
    conv = torch.nn.Conv2d(cin, cout, kernel, stride=stride, padding=kernel // 2, padding_mode=mode)
    x = torch.randn(2, cin, 24, 32)
    with torch.inference_mode():
        expected, got = conv(x), wide_conv(conv, x)
    assert got.shape == expected.shape and got.is_contiguous()
    assert torch.allclose(got, expected, atol=1e-5, rtol=1e-5)


def test_forward_on_the_cpu_is_the_plain_module_chain() -> None:
    """The CPU path (wide_conv for the 7x7 convolutions) computes what the modules in order compute."""
    torch.manual_seed(5)
    model = DepthFCN(TINY).eval()
    with torch.no_grad():
        model.head.weight.normal_(std=0.1)  # the mean head starts at zero: give it something to carry
    x = torch.randn(2, IN_CHANNELS, 32, 64)
    with torch.inference_mode():
        mean, scale = model(x)
        out = model.head(model.up(model.blocks(model.down(x))))
    assert torch.allclose(mean, out[:, :1] * TINY.output_unit, atol=1e-6)
    assert torch.allclose(scale, (torch.nn.functional.softplus(out[:, 1:]) + 1e-6) * TINY.output_unit, atol=1e-6)


def test_laplace_nll_matches_hand_computation_and_masks() -> None:
    mean = torch.tensor([[[[1.0, 2.0]]]])
    scale = torch.tensor([[[[0.5, 2.0]]]])
    target = torch.tensor([[[[2.0, 0.0]]]])
    mask = torch.tensor([[[[1.0, 0.0]]]])
    assert float(laplace_nll(mean, scale, target, mask)) == pytest.approx(1.0 / 0.5 + np.log(0.5))
    both = float(laplace_nll(mean, scale, target, torch.ones_like(mask)))
    assert both == pytest.approx(((1 / 0.5 + np.log(0.5)) + (2 / 2.0 + np.log(2.0))) / 2)
    # The scale that minimises the expected loss is the mean absolute error (Laplace MLE).
    errors = torch.tensor([0.1, 0.3, 0.2])
    losses = [float((errors / s + np.log(s)).mean()) for s in (0.1, 0.2, 0.4)]
    assert losses[1] < losses[0] and losses[1] < losses[2]


def test_checkpoint_round_trip_and_refusals(tmp_path: Path) -> None:
    model = DepthFCN(TINY)
    path = tmp_path / "m.pt"
    digest = save_checkpoint(model, path, META)
    assert digest == sha256_of(path)
    loaded = load_checkpoint(path, expected_sha256=digest, bins=64)
    x = torch.randn(1, IN_CHANNELS, 32, 64)
    with torch.inference_mode():
        assert torch.equal(loaded.model(x)[0], model.eval()(x)[0])
    assert loaded.meta["output"].startswith("seabed depth below the sonar")
    with pytest.raises(DataFileError, match="does not match the registered"):
        load_checkpoint(path, expected_sha256="0" * 64)
    with pytest.raises(DataFileError, match="trained on 64 range bins, the estimator uses 256"):
        load_checkpoint(path, bins=256)
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(DataFileError, match="junk.pt: not an sssbathy checkpoint") as refused:
        load_checkpoint(junk)
    assert "weights_only" not in str(refused.value)  # torch's advice to load code from the file is not passed on
    with pytest.raises(DataFileError, match="weights file not found"):
        load_checkpoint(tmp_path / "missing.pt")


def test_pickled_code_in_a_checkpoint_is_refused(tmp_path: Path) -> None:
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return (marker.touch, ())

    path = tmp_path / "evil.pt"
    torch.save({"state_dict": {}, "meta": Evil()}, path)
    with pytest.raises(DataFileError, match="not an sssbathy checkpoint"):
        load_checkpoint(path)
    assert not marker.exists()


def test_wrong_metadata_refused(tmp_path: Path) -> None:
    model = DepthFCN(TINY)
    path = tmp_path / "m.pt"
    save_checkpoint(model, path, META)
    blob = torch.load(path, weights_only=True)
    meta = json.loads(blob["meta"])
    meta["output"] = "depth below the surface"
    torch.save({"state_dict": blob["state_dict"], "meta": json.dumps(meta)}, path)
    (tmp_path / "m.pt.sha256").unlink()  # a checkpoint made elsewhere: only its metadata to go by
    with pytest.raises(DataFileError, match="checkpoint output is 'depth below the surface'"):
        load_checkpoint(path)


def test_tiling_is_seamless_and_deterministic() -> None:
    torch.manual_seed(0)
    model = DepthFCN(TINY).eval()
    x = np.random.default_rng(0).normal(size=(IN_CHANNELS, 200, 64)).astype(np.float32)
    m1, s1 = predict_side([model], x, window=32, overlap=0.5)
    m2, s2 = predict_side([model], x, window=32, overlap=0.5)
    np.testing.assert_array_equal(m1, m2)
    assert m1.shape == (200, 64) and (s1 > 0).all()
    short, _ = predict_side([model], x[:, :20], window=32)  # shorter than a window: padded
    assert short.shape == (20, 64)


def test_progress_reports_add_up_to_the_pings() -> None:
    """predict_side reports the pings each batch of windows finished: in order, summing to the line."""
    model = DepthFCN(TINY).eval()
    x = np.random.default_rng(0).normal(size=(IN_CHANNELS, 200, 64)).astype(np.float32)
    for pings, batch in ((200, 2), (200, 100), (20, 8)):
        reports: list[int] = []
        predict_side([model], x[:, :pings], window=32, overlap=0.5, batch=batch, on_pings=reports.append)
        assert sum(reports) == pings and all(r >= 0 for r in reports)
        assert len(reports) == -(-len(window_starts(max(pings, 32), 32, 16)) // batch)


def test_ensemble_is_a_mixture() -> None:
    torch.manual_seed(1)
    a, b = DepthFCN(TINY).eval(), DepthFCN(TINY).eval()
    x = np.random.default_rng(1).normal(size=(IN_CHANNELS, 32, 64)).astype(np.float32)
    (ma, sa), (mb, sb) = predict_side([a], x, window=32), predict_side([b], x, window=32)
    mm, sm = predict_side([a, b], x, window=32)
    np.testing.assert_allclose(mm, (ma + mb) / 2, atol=1e-6)
    expected_var = (sa**2 + sb**2) / 2 + ((ma - mm) ** 2 + (mb - mm) ** 2) / 2
    np.testing.assert_allclose(sm**2, expected_var, rtol=1e-4, atol=1e-8)
    # One member: std is the Laplace std sqrt(2) x scale.
    with torch.inference_mode():
        _, scale = a(torch.from_numpy(x[None]))
    np.testing.assert_allclose(sa, LAPLACE_STD * scale[0, 0].numpy(), rtol=1e-5)


def test_beta_nll_pulls_every_pixel_equally_and_keeps_the_scale_optimum() -> None:
    target = torch.zeros(1, 1, 1, 2)
    mask = torch.ones(1, 1, 1, 2)
    scale = torch.tensor([[[[0.1, 10.0]]]], requires_grad=True)
    mean = torch.tensor([[[[1.0, 1.0]]]], requires_grad=True)
    laplace_nll(mean, scale, target, mask).backward()
    plain = mean.grad.clone()
    np.testing.assert_allclose(plain.numpy().ravel(), [0.5 / 0.1, 0.5 / 10.0], rtol=1e-6)  # 1/s: the unsure pixel barely counts
    mean.grad = None
    scale.grad = None
    laplace_nll(mean, scale, target, mask, beta=1.0).backward()
    np.testing.assert_allclose(mean.grad.numpy().ravel(), [0.5, 0.5], rtol=1e-6)
    # the scale's gradient still vanishes at s = |d - mu|
    s = torch.tensor([[[[1.0, 1.0]]]], requires_grad=True)
    laplace_nll(mean.detach(), s, target, mask, beta=1.0).backward()
    np.testing.assert_allclose(s.grad.numpy(), 0.0, atol=1e-7)
