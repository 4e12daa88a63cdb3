"""`make perf`'s breakdown: the matrix products of an update are counted and timed alone, and
the limit that follows is above what PVP reaches."""

import json

import pytest
import torch
from conftest import run_cli

from benchsuite.perf import GemmRecorder, gemm_flops, replay_seconds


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


@pytest.mark.slow
def test_perf_prints_the_breakdown_and_writes_the_limit(tmp_path):
    out = tmp_path / "perf.json"
    done = run_cli("perf", "--warmup", "200", "--steps", "200", "--rounds", "1", "--out", str(out))
    assert done.returncode == 0, done.stderr
    text = " ".join(done.stdout.split())
    assert "GFLOPS measured here" in text and "of it" in text
    perf = json.loads(out.read_text())
    assert perf["gemm_ms"] + perf["update_other_ms"] == pytest.approx(perf["update_ms"])
    assert 0 < perf["gemm_ms"] < perf["update_ms"]
    assert perf["limit_steps_per_s"] > perf["pvp_steps_per_s"]
    assert perf["fraction_of_limit"] == pytest.approx(
        perf["pvp_steps_per_s"] / perf["limit_steps_per_s"]
    )
