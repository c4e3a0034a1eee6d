"""Wind distributions and annual energy, integrated as WISDEM's AEP component does."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from rotoropt.errors import InputError
from rotoropt.schedule.aep import (
    HOURS_PER_YEAR,
    Rayleigh,
    Weibull,
    annual_energy,
    energy_in,
    iec_class,
)


def test_constant_power_gives_power_times_hours_times_probability():
    P = 3.0e6
    dist = Weibull(2.3, 9.1)
    cut_in, cut_out = 3.0, 25.0
    want = P * 8760.0 * (dist.cdf(cut_out) - dist.cdf(cut_in))
    # two points: one trapezoid, the identity holds to the last bit
    assert annual_energy([cut_in, cut_out], [P, P], dist) == want
    # a fine, uneven grid: the sum telescopes
    V = np.unique(np.concatenate([np.linspace(cut_in, cut_out, 37), [3.3, 11.7, 11.71]]))
    assert annual_energy(V, np.full(V.size, P), dist) == pytest.approx(want, rel=1e-13)
    assert HOURS_PER_YEAR == 365 * 24


def test_nothing_is_produced_outside_the_curve():
    dist = Rayleigh(8.5)
    full = annual_energy([0.0, 100.0], [1.0, 1.0], dist)
    assert full == pytest.approx(8760.0 * (1.0 - math.exp(-math.pi / 4 * (100 / 8.5) ** 2)))
    part = annual_energy([4.0, 20.0], [1.0, 1.0], dist)
    assert part == pytest.approx(8760.0 * (dist.cdf(20.0) - dist.cdf(4.0)), rel=1e-14)
    assert part < full


def test_trapezoid_in_the_cdf_as_wisdem():
    # AEP = 8760 h * sum_i (P_i + P_{i+1})/2 (F_{i+1} - F_i) = 8760 h * np.trapezoid(P, F)
    V = np.linspace(3.0, 25.0, 50)
    P = np.minimum(0.5 * 1.225 * math.pi * 60.0**2 * 0.48 * V**3, 5e6)
    dist = Weibull.from_mean(2.0, 7.5)
    F = 1.0 - np.exp(-((V / dist.A) ** dist.k))
    trap = np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(F))
    assert annual_energy(V, P, dist) == pytest.approx(8760.0 * trap, rel=1e-12)


def test_availability_and_losses_scale_the_energy():
    V, P, dist = [3.0, 12.0, 25.0], [0.0, 5e6, 5e6], iec_class("II")
    base = annual_energy(V, P, dist)
    assert annual_energy(V, P, dist, availability=0.95, losses=0.1) == pytest.approx(
        base * 0.95 * 0.9, rel=1e-15)
    assert annual_energy(V, P, dist, availability=0.0) == 0.0


def test_cut_in_and_cut_out_clip_the_curve():
    dist = Rayleigh(10.0)
    V = np.array([0.0, 5.0, 10.0, 30.0])
    P = np.array([2.0, 2.0, 2.0, 2.0])
    got = annual_energy(V, P, dist, cut_in=3.0, cut_out=25.0)
    assert got == pytest.approx(2.0 * 8760.0 * (dist.cdf(25.0) - dist.cdf(3.0)), rel=1e-14)
    # a cut inside an interval interpolates the power linearly there
    ramp = annual_energy([0.0, 10.0], [0.0, 10.0], dist, cut_in=5.0)
    assert ramp == pytest.approx(annual_energy([5.0, 10.0], [5.0, 10.0], dist), rel=1e-15)


def test_rayleigh_cdf_is_wisdems_formula():
    V = np.linspace(0.0, 40.0, 81)
    dist = Rayleigh(10.0)
    np.testing.assert_allclose(dist.cdf(V), 1.0 - np.exp(-np.pi / 4.0 * (V / 10.0) ** 2),
                               rtol=1e-14, atol=1e-16)
    assert dist.k == 2.0
    assert dist.mean == 10.0
    # the Weibull with k = 2 and A = 2 mean / sqrt(pi) is the same distribution
    w = Weibull(2.0, 20.0 / math.sqrt(math.pi))
    np.testing.assert_allclose(w.cdf(V), dist.cdf(V), rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(w.pdf(V), dist.pdf(V), rtol=1e-13, atol=1e-16)
    assert isinstance(dist.cdf(5.0), float)
    assert dist.cdf(-1.0) == 0.0 and dist.pdf(-1.0) == 0.0


@pytest.mark.parametrize("k", [1.2, 2.0, 3.5])
def test_weibull_from_mean_has_that_mean(k):
    dist = Weibull.from_mean(k, 8.5)
    mean, _ = integrate.quad(lambda v: v * dist.pdf(v), 0.0, np.inf)
    assert mean == pytest.approx(8.5, rel=1e-9)
    assert dist.mean == pytest.approx(8.5, rel=1e-14)
    total, _ = integrate.quad(dist.pdf, 0.0, np.inf)
    assert total == pytest.approx(1.0, rel=1e-9)
    # the pdf is the derivative of the cdf
    v, h = 7.3, 1e-5
    assert dist.pdf(v) == pytest.approx((dist.cdf(v + h) - dist.cdf(v - h)) / (2 * h), rel=1e-7)


def test_weibull_pdf_at_zero():
    assert Weibull(1.0, 5.0).pdf(0.0) == pytest.approx(0.2)
    assert Weibull(2.0, 5.0).pdf(0.0) == 0.0
    assert Weibull(0.8, 5.0).pdf(0.0) == math.inf


@pytest.mark.parametrize("name, mean", [("I", 10.0), ("II", 8.5), ("III", 7.5), ("IV", 6.0),
                                        ("iib", 8.5), ("IA+", 10.0)])
def test_iec_classes_are_rayleigh_with_a_fifth_of_vref(name, mean):
    dist = iec_class(name)
    assert isinstance(dist, Rayleigh)
    assert dist.mean == pytest.approx(mean, rel=1e-15)


def test_iec_class_ii_mean_is_8_5_numerically():
    dist = iec_class("II")
    mean, _ = integrate.quad(lambda v: v * dist.pdf(v), 0.0, np.inf)
    assert mean == pytest.approx(8.5, rel=1e-9)


def test_iec_class_s_takes_a_mean():
    assert iec_class("S", mean=6.3).mean == 6.3
    with pytest.raises(InputError, match="class S needs"):
        iec_class("S")
    with pytest.raises(InputError, match="fixes the mean"):
        iec_class("II", mean=9.0)
    with pytest.raises(InputError, match="unknown IEC"):
        iec_class("V")


def test_energy_units():
    assert energy_in(2.5e9, "GWh") == 2.5
    assert energy_in(2.5e9) == 2500.0
    assert energy_in(2.5e9, "kWh") == 2.5e6
    with pytest.raises(InputError, match="unknown energy unit"):
        energy_in(1.0, "J")


@pytest.mark.parametrize("args, kw, match", [
    (([3.0, 2.0, 25.0], [0.0, 1.0, 1.0]), {}, "strictly increasing"),
    (([3.0, 3.0, 25.0], [0.0, 1.0, 1.0]), {}, "strictly increasing"),
    (([3.0, 10.0], [0.0, np.nan]), {}, "power must be finite"),
    (([3.0, 10.0], [0.0, np.inf]), {}, "power must be finite"),
    (([3.0, 10.0, 20.0], [0.0, 1.0]), {}, "one value per wind speed"),
    (([3.0], [1.0]), {}, "at least two"),
    (([-1.0, 3.0], [0.0, 1.0]), {}, ">= 0"),
    (([3.0, np.nan], [0.0, 1.0]), {}, "finite"),
    (([3.0, 10.0], [0.0, 1.0]), {"availability": 1.2}, "availability"),
    (([3.0, 10.0], [0.0, 1.0]), {"losses": 1.0}, "losses"),
    (([3.0, 10.0], [0.0, 1.0]), {"cut_in": 2.0}, "within the power curve"),
    (([3.0, 10.0], [0.0, 1.0]), {"cut_in": 8.0, "cut_out": 5.0}, "below cut-out"),
])
def test_annual_energy_refuses_bad_input(args, kw, match):
    with pytest.raises(InputError, match=match):
        annual_energy(*args, Rayleigh(8.0), **kw)


def test_distribution_parameters_are_checked():
    for k, A in ((0.0, 5.0), (-1.0, 5.0), (2.0, 0.0), (2.0, -3.0), (np.nan, 5.0), (2.0, np.inf)):
        with pytest.raises(InputError):
            Weibull(k, A)
    with pytest.raises(InputError, match="mean"):
        Weibull.from_mean(2.0, 0.0)
    with pytest.raises(InputError, match="k"):
        Weibull.from_mean(0.0, 8.0)
    with pytest.raises(InputError, match="mean"):
        Rayleigh(-1.0)
    with pytest.raises(InputError, match="cdf"):
        annual_energy([3.0, 10.0], [1.0, 1.0], object())


def test_matches_wisdem_aep_component():
    """Against WISDEM's own OpenMDAO components, where WISDEM is installed (extra 'compare')."""
    pytest.importorskip("wisdem")
    om = pytest.importorskip("openmdao.api")
    from wisdem.commonse.distribution import WeibullWithMeanCDF
    from wisdem.rotorse.rotor_power import AEP

    n = 60
    V = np.linspace(3.0, 25.0, n)
    P = np.minimum(0.5 * 1.225 * math.pi * 120.0**2 * 0.47 * V**3, 15e6)
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("cdf", WeibullWithMeanCDF(nspline=n))
    prob.model.add_subsystem("aep", AEP(nspline=n))
    prob.model.connect("cdf.F", "aep.CDF_V")
    prob.setup()
    prob.set_val("cdf.x", V)
    prob.set_val("cdf.k", 2.2)
    prob.set_val("cdf.xbar", 8.5)
    prob.set_val("aep.P", P)
    prob.set_val("aep.lossFactor", 0.9)
    prob.run_model()
    wisdem_kwh = float(prob.get_val("aep.AEP")[0])
    ours = annual_energy(V, P, Weibull.from_mean(2.2, 8.5), availability=0.9)
    assert energy_in(ours, "kWh") == pytest.approx(wisdem_kwh, rel=1e-12)
