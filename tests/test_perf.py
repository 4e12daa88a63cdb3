"""`make perf`'s breakdown: the matrix products of an update are counted and timed alone, and
the limit that follows is above what PVP reaches."""

import json

import numpy as np
import pytest
import torch
from conftest import run_cli
from scipy import stats

from benchsuite.perf import GemmRecorder, contiguous, gemm_flops, replay_seconds, round_ratios


def test_the_recorder_counts_the_flops_of_every_matrix_product_forward_and_backward():
    torch.manual_seed(0)
    layer = torch.nn.Linear(39, 256)
    weights = torch.randn(2, 256, 8, requires_grad=True)
    x = torch.randn(128, 39, requires_grad=True)
    with GemmRecorder() as recorder:
        hidden = layer(x)  # addmm: 128 x 39 x 256
        out = torch.bmm(hidden.expand(2, -1, -1), weights)  # bmm: 2 x 128 x 256 x 8
        out.sum().backward()
    flops = [gemm_flops(func, layouts) for func, layouts, _ in recorder.calls]
    forward = 2 * 128 * 39 * 256 + 2 * 2 * 128 * 256 * 8
    # backward: each product's two input gradients, each as many FLOPs as its forward
    assert flops[:2] == [2 * 128 * 39 * 256, 2 * 2 * 128 * 256 * 8]
    assert sum(flops) == 3 * forward
    assert replay_seconds(recorder.calls, repeats=2) > 0
    assert recorder.seconds > 0  # the products' own time where they ran
    # the backward's transposed operands, made contiguous: the same products and FLOPs
    assert any(not _is_contiguous(layouts) for func, layouts, _ in recorder.calls)
    plain = contiguous(recorder.calls)
    assert all(_is_contiguous(layouts) for _, layouts, _ in plain)
    assert [gemm_flops(func, layouts) for func, layouts, _ in plain] == flops
    assert replay_seconds(plain, repeats=2) > 0


def _is_contiguous(layouts) -> bool:
    matrices = [layout for layout in layouts if isinstance(layout, tuple) and len(layout) == 2]
    return all(stride == torch.empty(shape).stride() for shape, stride in matrices[-2:])


def test_the_ratio_of_paired_rounds_has_its_spread_an_interval_and_a_warning():
    pvp, sb3 = [80.0, 90.0, 70.0], [100.0, 100.0, 80.0]
    ratios = [0.8, 0.9, 0.875]
    found = round_ratios(pvp, sb3)
    assert found["ratio_rounds"] == pytest.approx(ratios)
    assert (found["ratio_min"], found["ratio_max"]) == pytest.approx((0.8, 0.9))
    logs = np.log(ratios)
    half = stats.t.ppf(0.975, 2) * np.std(logs, ddof=1) / np.sqrt(3)
    expected = np.exp(logs.mean() - half), np.exp(logs.mean() + half)
    assert (found["ratio_low"], found["ratio_high"]) == pytest.approx(expected)
    assert found["rounds_disagree"]  # 0.9 is 12.5% above 0.8
    steady = round_ratios([80.0, 84.0], [100.0, 100.0])
    assert not steady["rounds_disagree"] and steady["ratio_low"] < 0.82 < steady["ratio_high"]
    one = round_ratios([80.0], [100.0])
    assert one["ratio_low"] is None and one["ratio_high"] is None


@pytest.mark.slow
def test_perf_prints_the_breakdown_and_writes_the_limit(tmp_path):
    out = tmp_path / "perf.json"
    done = run_cli("perf", "--warmup", "200", "--steps", "200", "--rounds", "2", "--out", str(out))
    assert done.returncode == 0, done.stderr
    text = " ".join(done.stdout.split())
    assert "GFLOPS measured here" in text and "of it" in text and "95% interval" in text
    perf = json.loads(out.read_text())
    assert perf["gemm_ms"] + perf["update_other_ms"] == pytest.approx(perf["update_ms"])
    assert 0 < perf["gemm_ms"] < perf["update_ms"]
    assert perf["gemm_in_update_gflops"] > 0 and perf["gemm_plain_gflops"] > 0
    assert perf["gemm_share_of_plain"] == pytest.approx(
        perf["gemm_in_update_gflops"] / perf["gemm_plain_gflops"]
    )
    assert "a plain sgemm of their shapes" in text
    assert perf["limit_steps_per_s"] > perf["pvp_steps_per_s"]
    assert perf["bfloat16_speedup"] == pytest.approx(
        perf["update_float32_ms"] / perf["update_bfloat16_ms"]
    )
    assert "with precision: bfloat16" in done.stdout
    assert 0 < perf["update_floor_ms"] < perf["update_ms"]
    assert perf["lockstep_ceiling"] > 1.0 and "ten seeds in lockstep" in text
    assert len(perf["ratio_rounds"]) == 2 and perf["ratio_min"] <= perf["ratio_max"]
    assert ("warning: the rounds' ratios" in done.stderr) == perf["rounds_disagree"]
    assert perf["fraction_of_limit"] == pytest.approx(
        perf["pvp_steps_per_s"] / perf["limit_steps_per_s"]
    )
