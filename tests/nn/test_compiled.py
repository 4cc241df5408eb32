"""The compiled forward pass: the same outputs as eager to float32 rounding, and eager when compiling cannot work."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import torch

from sssbathy.nn import compiled
from sssbathy.nn.infer import predict_side
from sssbathy.nn.inputs import IN_CHANNELS
from sssbathy.nn.model import Architecture, DepthFCN

TINY = Architecture(width=4, blocks=1)


@pytest.fixture(autouse=True)
def fresh_process_state(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test starts as a new process would: nothing compiled, nothing failed."""
    monkeypatch.setattr(compiled, "_compiled", {})
    monkeypatch.setattr(compiled, "_failed", [])


def _model_and_line(pings: int) -> tuple[DepthFCN, np.ndarray]:
    torch.manual_seed(3)
    model = DepthFCN(TINY).eval()
    with torch.no_grad():  # a correction head that is not zero, so the network's output shows
        model.head.weight.normal_(0.0, 0.1)
    x = np.random.default_rng(3).normal(size=(IN_CHANNELS, pings, 32)).astype(np.float32)
    return model, x


def test_without_a_compiler_the_network_runs_eagerly_with_one_warning(monkeypatch: pytest.MonkeyPatch,
                                                                      caplog: pytest.LogCaptureFixture) -> None:
    monkeypatch.setattr(compiled, "compiler_missing", lambda: "no C++ compiler (g++) on the PATH")
    model, x = _model_and_line(70)
    with caplog.at_level(logging.WARNING):
        mean, std = predict_side([model, model], x, window=16, batch=3, compiled=True)
    eager_mean, eager_std = predict_side([model], x, window=16, batch=3)
    np.testing.assert_array_equal(mean, eager_mean)  # eager exactly: the same code ran
    np.testing.assert_allclose(std, eager_std, rtol=1e-6)
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert warnings == ["estimators.fcn: compile: the network runs eagerly (no C++ compiler (g++) on the PATH)"]


def test_a_compile_failure_falls_back_to_eager(monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture) -> None:
    def broken(fn, **_: object):
        def call(x: torch.Tensor):
            raise RuntimeError("inductor: C++ compile error\nmore lines")
        return call

    monkeypatch.setattr(compiled, "compiler_missing", lambda: None)
    monkeypatch.setattr(torch, "compile", broken)
    model, x = _model_and_line(40)
    with caplog.at_level(logging.WARNING):
        mean, _ = predict_side([model], x, window=16, batch=2, compiled=True)
    np.testing.assert_array_equal(mean, predict_side([model], x, window=16, batch=2)[0])
    assert "the network runs eagerly (RuntimeError: inductor: C++ compile error)" in caplog.text


@pytest.mark.skipif(compiled.compiler_missing() is not None, reason="no C++ compiler for inductor")
def test_compiled_outputs_equal_eager_to_float32_rounding() -> None:
    """A line of 70 pings in windows of 16 (the last batch filled up): compiled and eager agree."""
    model, x = _model_and_line(70)
    eager_mean, eager_std = predict_side([model], x, window=16, batch=3)
    mean, std = predict_side([model], x, window=16, batch=3, compiled=True)
    assert not compiled._failed
    np.testing.assert_allclose(mean, eager_mean, rtol=0, atol=1e-5)
    np.testing.assert_allclose(std, eager_std, rtol=1e-4, atol=1e-7)
