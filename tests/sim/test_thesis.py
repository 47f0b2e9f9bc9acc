import pytest

from colorshift.sim import thesis


def test_table3_as_printed():
    assert thesis.table3(620).phi_per_m == 6.89e-3
    assert thesis.table3(510).phi_per_m == 3.31e-2
    assert thesis.table3(440).phi_per_m == 6.39e-3


def test_printed_phi_are_reproduced_with_20C_and_0_77_g_per_l():
    assert thesis.phi_reproduced(620, alpha_per_m=0.002755) == pytest.approx(6.89e-3, abs=5e-6)
    assert thesis.phi_reproduced(440) == pytest.approx(6.39e-3, abs=5e-6)
    # 510 nm: reproduced only with the right alpha (3.25e-2), not the printed 3.25e-3.
    assert thesis.phi_reproduced(510, alpha_per_m=0.0325) == pytest.approx(3.31e-2, abs=5e-5)
    assert thesis.phi_reproduced(510) != pytest.approx(3.31e-2, rel=0.5)


def test_eq_2_3_literally_is_not_table3():
    assert thesis.eq_2_3_as_printed() == pytest.approx(0.01767, abs=1e-5)
    assert 1 / thesis.table3(620).phi_per_m == pytest.approx(145.14, abs=0.01)
    assert thesis.PRINTED_MULTIPLIERS["red"] * 1000 == pytest.approx(145.17, abs=0.01)


def test_corrected_coefficients():
    a = thesis.corrected([440.0, 510.0, 620.0])
    assert a[2] == pytest.approx(0.2815, abs=5e-4)
    assert a[2] / thesis.table3(620).phi_per_m > 40
    assert thesis.corrected_sea_salt_g_per_l() == pytest.approx(35.54, abs=0.05)


def test_appendix_phi_differ_from_table3():
    assert thesis.APPENDIX_PHI_PER_M["green"] == thesis.APPENDIX_PHI_PER_M["red"]
    assert thesis.APPENDIX_PHI_PER_M["blue"] != thesis.table3(440).phi_per_m
