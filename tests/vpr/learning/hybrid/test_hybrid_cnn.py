"""The hybrid preprocessing CNN: shapes, circular padding, init, presets, config errors."""

from __future__ import annotations

import pytest
import torch

from vpr.holistic.backends import torch_planes as wt
from vpr.learning.hybrid.cnn import (
    DEFAULT_CONF,
    PRESETS,
    ExpELU,
    PanoramaConv2d,
    PreprocessingCNN,
    pad_panorama,
    recalibrate_batch_norm,
    resolve_conf,
)


def test_shapes_and_range():
    net = PreprocessingCNN.from_preset("mw", filters=8).eval()
    with torch.no_grad():
        y = net(torch.rand(2, 3, 16, 40))
    assert y.shape == (2, 3, 16, 40)
    assert float(y.min()) > 0 and float(y.max()) < 1


def test_presets_kernel_sizes():
    assert PRESETS["vc"]["kernel_width"] == 3 and PRESETS["mw"]["kernel_width"] == 5
    for preset, k in (("vc", 3), ("mw", 5)):
        convs = [m for m in PreprocessingCNN(preset=preset).modules() if isinstance(m, PanoramaConv2d)]
        assert len(convs) == 6
        assert all(c.kernel_size == (7, k) and c.out_channels == 40 and c.stride == (1, 1) for c in convs)


def test_batch_norm_and_activation_settings():
    net = PreprocessingCNN(preset="vc")
    bns = [m for m in net.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    assert len(bns) == 6
    assert all(b.momentum == 0.01 and b.eps == 1e-3 and b.affine for b in bns)
    assert sum(isinstance(m, torch.nn.ELU) for m in net.modules()) == 6
    assert net.head.kernel_size == (1, 1) and net.head.out_channels == 3


def test_init_xavier_uniform_zero_bias():
    torch.manual_seed(0)
    net = PreprocessingCNN(preset="mw")
    for m in net.modules():
        if isinstance(m, torch.nn.Conv2d):
            fan_in = m.in_channels * m.kernel_size[0] * m.kernel_size[1]
            fan_out = m.out_channels * m.kernel_size[0] * m.kernel_size[1]
            bound = (6.0 / (fan_in + fan_out)) ** 0.5
            assert float(m.weight.detach().abs().max()) <= bound + 1e-7
            assert float(m.weight.detach().abs().max()) > 0.8 * bound
            assert torch.count_nonzero(m.bias) == 0


@pytest.mark.parametrize("shift", [1, 7, 23])
def test_rolling_columns_rolls_output(shift):
    torch.manual_seed(1)
    net = PreprocessingCNN.from_preset("vc", filters=6, layers=3).eval()
    x = torch.rand(1, 3, 12, 30)
    y = net(x)
    y_rolled = net(torch.roll(x, shift, dims=-1))
    torch.testing.assert_close(y_rolled, torch.roll(y, shift, dims=-1), atol=1e-5, rtol=1e-5)


def test_padding_is_circular_along_width_and_reflect_along_height():
    x = torch.arange(12.0).view(1, 1, 3, 4)
    p = pad_panorama(x, 1, 2)
    assert p.shape == (1, 1, 5, 8)
    torch.testing.assert_close(p[0, 0, 1], torch.tensor([2.0, 3, 0, 1, 2, 3, 0, 1]))
    torch.testing.assert_close(p[0, 0, 0], p[0, 0, 2])  # reflection: row -1 = row 1


def test_unknown_key_and_preset_errors():
    with pytest.raises(ValueError, match="unknown CNN config key.*valid keys"):
        PreprocessingCNN({"filter": 3})
    with pytest.raises(ValueError, match="unknown CNN preset 'xx'.*'mw', 'vc'"):
        resolve_conf(preset="xx")
    with pytest.raises(ValueError, match="odd kernel"):
        resolve_conf({"kernel_width": 4})
    assert set(resolve_conf()) == set(DEFAULT_CONF)


def test_bad_input_shape():
    with pytest.raises(ValueError, match="expected \\[B x 3 x H x W\\]"):
        PreprocessingCNN(preset="vc")(torch.rand(1, 1, 8, 8))


def test_gradcheck_float64():
    torch.manual_seed(0)
    net = PreprocessingCNN.from_preset("vc", filters=2, layers=1).double().eval()
    x = torch.rand(1, 3, 5, 6, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(net, (x,), eps=1e-6, atol=1e-5)


def test_exp_elu_equals_elu_to_rounding(monkeypatch):
    """The compiled ``exp(x) - 1`` ELU against torch's (``expm1``): values within 2^-23 (about 2^-24
    seen), gradients within float rounding, the channels-last layout kept."""
    monkeypatch.setenv(wt.COMPILE_ENV, "1")
    g = torch.Generator().manual_seed(3)
    x = (3 * torch.randn(2, 5, 7, 12, generator=g)).contiguous(memory_format=torch.channels_last)
    x[0, 0, 0, :3] = torch.tensor([0.0, -1e-9, 1e-9])  # at and around the kink
    a, b = x.clone().requires_grad_(True), x.clone().requires_grad_(True)
    ya, yb = ExpELU()(a), torch.nn.functional.elu(b)
    assert ya.is_contiguous(memory_format=torch.channels_last)
    assert (ya - yb).abs().max().item() <= 2.0**-23
    assert torch.equal(ya[x > 0], x[x > 0])  # the identity branch is exact
    grad = torch.randn(x.shape, generator=g)
    ya.backward(grad)
    yb.backward(grad)
    torch.testing.assert_close(a.grad, b.grad, atol=1e-6, rtol=1e-6)
    assert "elu" in wt._COMPILED and "elu_backward" in wt._COMPILED  # the compiled path ran
    assert not wt._COMPILED.get("failed", False)


def test_exp_elu_falls_back_to_elu(monkeypatch):
    x = torch.randn(3, 4, 5, 6, generator=torch.Generator().manual_seed(4))
    monkeypatch.setenv(wt.COMPILE_ENV, "0")
    assert torch.equal(ExpELU()(x), torch.nn.functional.elu(x))

    def broken(*_args, **_kwargs):
        raise RuntimeError("no C++ compiler")

    monkeypatch.setenv(wt.COMPILE_ENV, "1")
    monkeypatch.setattr(wt, "_COMPILED", {})
    monkeypatch.setattr(torch, "compile", broken)
    a = x.clone().requires_grad_(True)
    with pytest.warns(RuntimeWarning, match="torch.compile failed.*F.elu"):
        y = ExpELU()(a)
    assert torch.equal(y, torch.nn.functional.elu(x))
    y.sum().backward()  # compilation is off now: the eager backward
    assert torch.equal(a.grad, torch.where(x > 0, 1.0, y.detach() + 1))  # d elu / dx = elu(x) + 1 below 0
    torch.testing.assert_close(a.grad, torch.where(x > 0, 1.0, torch.exp(x)))


def test_batch_norm_recalibration_makes_eval_match_training():
    torch.manual_seed(0)
    net = PreprocessingCNN.from_preset("vc", filters=8, layers=3)
    x = torch.rand(6, 3, 16, 40) * 0.3 + 0.2
    net.train()
    with torch.no_grad():
        for _ in range(5):  # a short training: momentum 0.01 keeps ~95 % of the initial statistics
            net(x)
        y_train = net(x)
    # the first layer's activations have a variance far below the initial running variance of 1
    assert float(net.body[2].running_var.mean()) > 0.5
    assert not torch.allclose(net.eval()(x), y_train, atol=1e-2)
    assert recalibrate_batch_norm(net.train(), [x[:3], x[3:]]) == 2
    bns = [m for m in net.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    assert net.training and all(b.momentum == 0.01 for b in bns)  # mode and momenta restored
    assert float(net.body[2].running_var.mean()) < 0.1
    with torch.no_grad():
        recalibrate_batch_norm(net, [x])  # over the very batch: eval-mode output = training-mode output
        assert torch.allclose(net.eval()(x), y_train, atol=2e-3)
    assert not net.training


def test_batch_norm_recalibration_errors():
    with pytest.raises(ValueError, match="has no batch norm"):
        recalibrate_batch_norm(torch.nn.Conv2d(3, 3, 1), [torch.rand(1, 3, 4, 4)])
    with pytest.raises(ValueError, match="no batches given"):
        recalibrate_batch_norm(PreprocessingCNN.from_preset("vc", filters=4, layers=1), [])
