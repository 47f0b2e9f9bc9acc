import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim.water.phase_functions import (FournierForand, HenyeyGreenstein, PetzoldHarbor,
                                       phase_function)


def _norm(pf):
    mu, p = pf._fine_grid()
    return 2 * np.pi * np.trapezoid(p, mu)


def test_fournier_forand_reproduces_mobley_2002_petzold_fit():
    # Mobley, Sundman & Boss (2002): n = 1.10, mu = 3.5835 gives bb/b = 0.0183.
    assert FournierForand.analytic_backscatter_fraction(1.10, 3.5835) == pytest.approx(0.0183, abs=2e-4)
    ff = FournierForand.from_backscatter_fraction(0.0183)
    assert ff.n == pytest.approx(1.10, abs=1e-3)
    assert ff.mu_slope == pytest.approx(3.5835, abs=2e-3)
    assert _norm(ff) == pytest.approx(1.0, abs=2e-3)
    assert ff.backscatter_fraction == pytest.approx(0.0183, rel=0.01)


@pytest.mark.parametrize("g", [0.0, 0.5, 0.924])
def test_henyey_greenstein_mean_cosine_is_g(g):
    hg = HenyeyGreenstein(g)
    assert _norm(hg) == pytest.approx(1.0, abs=1e-4)
    assert hg.mean_cosine == pytest.approx(g, abs=1e-4)


def test_petzold_harbor_is_normalised_and_forward_peaked():
    pz = PetzoldHarbor()
    assert _norm(pz) == pytest.approx(1.0, abs=1e-6)
    # Petzold's harbor waters have B/S about 0.013-0.02 and mean cosine about 0.92.
    assert 0.010 < pz.backscatter_fraction < 0.03
    assert 0.88 < pz.mean_cosine < 0.96


def test_bin_averages_keep_the_mass():
    edges = np.linspace(-1, 1, 129)
    ff = FournierForand.from_backscatter_fraction(0.0183)
    assert 2 * np.pi * np.sum(ff.bin_averages(edges) * np.diff(edges)) == pytest.approx(1.0, abs=2e-3)


def test_registry_refuses_unknown_and_mismatched_parameters():
    with pytest.raises(InputError, match="choose one of"):
        phase_function("rayleigh-ish")
    with pytest.raises(InputError):
        phase_function("henyey-greenstein", backscatter_fraction=0.02)
    with pytest.raises(InputError):
        phase_function("henyey-greenstein", g=1.5)
