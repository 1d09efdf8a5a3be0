"""The Grid Convergence Index (Celik et al. 2008) against exactly known convergence."""

import math

import pytest

from wallimpact.uncertainty import gci, observed_order


@pytest.mark.parametrize("p_true", [1.0, 1.5, 2.0])
def test_order_and_extrapolation_are_exact_for_a_power_law(p_true):
    # phi(h) = phi0 + C h^p exactly: the three-level estimate recovers p and phi0 to round-off.
    h = (0.01, 0.02, 0.04)
    phi = tuple(100.0 + 5e3 * x ** p_true for x in h)
    res = gci(h, phi)
    assert res.convergence == "monotone"
    assert res.order == pytest.approx(p_true, rel=1e-9)
    assert res.phi_extrapolated == pytest.approx(100.0, rel=1e-9)
    # GCI_fine is the safety factor times the exact relative error of the fine value.
    true_err = abs(phi[0] - 100.0) / phi[0]
    assert res.gci_fine == pytest.approx(1.25 * true_err, rel=1e-9)
    assert res.gci_medium == pytest.approx(1.25 * abs(phi[1] - 100.0) / phi[1], rel=1e-9)


def test_non_constant_refinement_ratio_is_iterated():
    h = (0.01, 0.015, 0.03)  # r21 = 1.5, r32 = 2
    phi = tuple(2.0 - 30.0 * x ** 2 for x in h)
    p, s = observed_order(h, phi)
    assert s > 0 and p == pytest.approx(2.0, rel=1e-8)


def test_oscillatory_convergence_falls_back_to_order_one_and_safety_three():
    res = gci((0.01, 0.02, 0.04), (1.0, 1.1, 0.95))
    assert res.convergence == "oscillatory" and res.safety_factor == 3.0 and res.order_used == 1.0
    assert res.gci_fine == pytest.approx(3.0 * 0.1 / 1.0 / (2.0 - 1.0))


@pytest.mark.parametrize("p_true", [1.0, 2.0])
def test_divergence_is_not_read_as_convergence(p_true):
    # phi(h) = phi0 + C h^-p: the differences grow as the grid is refined.  |ln|e32/e21|| is the
    # same as for h^p convergence, so only the ratio's size tells them apart (Stern et al. 2001:
    # R = e21/e32 > 1 is divergence); the index falls back to order 1 and Fs = 3 on the finest pair.
    h = (0.01, 0.02, 0.04)
    phi = tuple(100.0 + 1e-3 * x ** -p_true for x in h)
    res = gci(h, phi)
    assert res.convergence == "divergent" and res.safety_factor == 3.0 and res.order_used == 1.0
    assert res.gci_fine == pytest.approx(3.0 * abs(phi[0] - phi[1]) / phi[0], rel=1e-12)
    # the same differences in converging order stay a credible monotone estimate
    assert gci(h, phi[::-1]).convergence == "monotone"


def test_a_stalled_coarse_pair_is_divergence():
    res = gci((0.01, 0.02, 0.04), (1.2, 1.0, 1.0))  # e32 = 0, e21 != 0
    assert res.convergence == "divergent" and res.gci_fine == pytest.approx(3.0 * 0.2 / 1.2)


def test_an_incredible_order_is_not_trusted():
    res = gci((0.01, 0.02, 0.04), (1.0, 1.0001, 1.1))  # p ~ 10: the fine pair is converged by luck
    assert res.convergence == "not credible order" and res.safety_factor == 3.0


def test_levels_must_be_ordered():
    with pytest.raises(ValueError):
        gci((0.02, 0.01, 0.04), (1, 2, 3))
    assert math.isnan(observed_order((0.01, 0.02, 0.04), (1.0, 1.0, 2.0))[0])
