"""Smoke test of the benchmark scripts: they import, and one tiny case of each kind runs.

Benchmarks assert no time; this only checks that they do not break silently as the
code under them changes. The CCBlade parts need wisdem and skip without it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_path

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def bench_modules():
    sys.path.insert(0, str(BENCH))
    try:
        import aims
        import bench_speed
        import cold_start
        import design
        import run_all

        yield dict(aims=aims, bench_speed=bench_speed, cold_start=cold_start, design=design,
                   run_all=run_all)
    finally:
        sys.path.remove(str(BENCH))


def test_aim_verdicts(bench_modules):
    A = bench_modules["aims"].AIMS
    assert A["point_flat"].verdict(12.0) == "met"
    assert A["point_flat"].verdict(9.9) == "not met"
    assert A["schedule"].verdict(0.29) == "met" and A["schedule"].verdict(0.3) == "not met"
    assert A["exponent"].verdict(1.1) == "met" and A["exponent"].verdict(1.2) == "not met"
    assert A["design"].verdict(60.0, extra_ok=False) == "not met"
    assert A["surface"].verdict(None) == "n/a"


@pytest.mark.shared
def test_one_point_case_and_summary(bench_modules, capsys):
    pytest.importorskip("wisdem.ccblade.ccblade")
    shared_path("iea15-openfast", "IEA-15-240-RWT_AeroDyn15_blade.dat")
    bs = bench_modules["bench_speed"]
    cc = bs.common.ccblade_module()
    out = bs.run_case("IEA-15 flat", *bs.iea15_case(cc, False), repeats=2, skip_surface=True)
    p = out["point"]
    assert p["rotoropt"] > 0 and p["ccblade"] > 0 and p["ratio"] > 0
    assert out["point_ok"]
    assert abs(out["cp"] - out["ccb_cp"]) < 0.02  # own polar fits: C_P within ~2 %
    rows = bench_modules["run_all"].print_summary({"point": {"iea15-flat": out}})
    assert rows[0]["aim"] == "point_flat" and rows[0]["verdict"] in ("met", "not met")
    assert "one point, IEA-15 flat" in capsys.readouterr().out


def test_tiny_design_against_slsqp(bench_modules):
    pytest.importorskip("wisdem.ccblade.ccblade")
    ds = bench_modules["design"]
    d = ds.aim_design(12, ds.ccblade_module(), rounds=1, thrust_fraction=0.8)
    assert d["status"] == "optimal" and d["slsqp_success"]
    # both optimisers meet the cap and reach the same optimum to the codes' agreement
    assert d["thrust_rot"] <= d["thrust_cap"] * (1 + 1e-6)
    assert d["thrust_ccb"] <= d["thrust_cap"] * (1 + 1e-4)
    assert np.isclose(d["cp_rot_own"], d["cp_ccb_own"], atol=1e-4)
    assert d["ratio"] > 0
