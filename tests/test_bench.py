"""Tests of the bench's output format (the timings themselves are measured, never asserted)."""

import json

import numpy as np

import brachio.bench as bench_module
from brachio.cli import main


class _FakeTrajectory:
    def __init__(self, times):
        self.stats = {"solve_time": np.asarray(times), "sqp_iterations": np.ones(len(times)), "fallback": np.arange(len(times)) == 1}


def test_bench_json_has_the_issue_keys(tmp_path, monkeypatch):
    """`brachio bench --json` writes paper/n50 medians and p99s in ms and the paper run's wall time in s."""
    calls = []

    def fake_run(scenario, settings, robot, progress=None):
        calls.append((settings.horizon, settings.mode, settings.qp_solver, settings.structure))
        return _FakeTrajectory([0.001, 0.002, 0.003])

    monkeypatch.setattr(bench_module, "run_scenario", fake_run)
    path = tmp_path / "bench.json"
    assert main(["bench", "--json", str(path), "--repeats", "1"]) == 0
    result = json.loads(path.read_text())
    assert set(result["paper"]) == set(result["n50"]) == {"median_ms", "p99_ms", "fallbacks"}
    assert result["paper"]["fallbacks"] == 1  # the fake runs' one fallback call
    assert result["paper"]["median_ms"] == 2.0
    assert result["paper_run_s"] >= 0.0
    # paper (SQP), N = 50 (RTI), the longer RTI horizons (the QP structure as the default "auto" resolves it),
    # N = 50 condensed and sparse alternately, paper (RTI), then paper and N = 50 with every QP sent to ProxSuite
    assert calls == [
        (5, "sqp", "chain", "condensed"), (50, "rti", "chain", "condensed"),
        (25, "rti", "chain", "condensed"), (100, "rti", "chain", "sparse"), (200, "rti", "chain", "sparse"), (400, "rti", "chain", "sparse"),
        (50, "rti", "chain", "condensed"), (50, "rti", "chain", "sparse"),
        (5, "rti", "chain", "condensed"), (5, "sqp", "proxsuite", "condensed"), (50, "rti", "proxsuite", "condensed"),
    ]  # fmt: skip
    for key in ("paper_rti", "paper_proxsuite_only", "n50_proxsuite_only", "n25", "n100", "n200", "n400", "n50_condensed", "n50_sparse"):
        assert set(result[key]) == {"median_ms", "p99_ms", "fallbacks"}


def test_paper_rti_is_an_extra_key_on_request(monkeypatch):
    """bench(paper_rti=True) adds the paper's settings in RTI mode under "paper_rti", beside the required keys."""
    modes = []

    def fake_run(scenario, settings, robot, progress=None):
        modes.append((settings.horizon, settings.mode))
        return _FakeTrajectory([0.001, 0.002, 0.003])

    monkeypatch.setattr(bench_module, "run_scenario", fake_run)
    result = bench_module.bench(repeats=1, paper_rti=True)
    assert {"paper", "n50", "paper_run_s", "paper_rti"} <= set(result)
    assert set(result["paper_rti"]) == {"median_ms", "p99_ms", "fallbacks"}
    assert modes[:2] == [(5, "sqp"), (50, "rti")] and modes[-1] == (5, "rti")
