"""Parameter sets: validation, derived quantities, the physical-to-scaled map (16)-(17)."""

import math

import pytest

from stickslip_ctrl import DrillingParameters, PhysicalDrillingSystem, besselink2016

VALID = dict(n=4, psi=364.76, eta=12.0, gamma=1.9, lam=7.0, beta=0.6, rho=10.0, omega0=6.0, v0=5.4)

# A physical system of plausible magnitudes (SI units); only used to check the scaling.
PHYSICAL = dict(
    M=3.0e4,
    D=2.0e4,
    K=7.0e5,
    C=900.0,
    I1=150.0,
    I2=2000.0,
    n=4,
    a=0.108,
    eps=5.0e7,
    zeta=0.6,
    sigma=6.0e7,
    l=1.2e-3,
    mu=0.6,
    xi=1.0,
    V0=0.01,
    Omega0=10.47,
)


@pytest.mark.parametrize("field", ["psi", "eta", "lam", "rho", "omega0", "v0"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_positive_fields(field, value):
    with pytest.raises(ValueError, match=rf"DrillingParameters\.{field} must be > 0.*{value}"):
        DrillingParameters(**{**VALID, field: value})


@pytest.mark.parametrize("field", ["gamma", "beta"])
def test_nonnegative_fields(field):
    assert getattr(DrillingParameters(**{**VALID, field: 0.0}), field) == 0.0
    with pytest.raises(ValueError, match=rf"DrillingParameters\.{field} must be >= 0"):
        DrillingParameters(**{**VALID, field: -0.1})


@pytest.mark.parametrize("field", sorted(VALID))
@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_every_field_must_be_finite(field, value):
    with pytest.raises(ValueError, match=rf"DrillingParameters\.{field} must be"):
        DrillingParameters(**{**VALID, field: value})


@pytest.mark.parametrize(
    "value, error", [(0, ValueError), (-2, ValueError), (2.5, ValueError), ("4", TypeError), (True, TypeError)]
)
def test_blade_count_is_a_positive_integer(value, error):
    # a number out of range is a ValueError, a non-number (a string, a bool) a TypeError
    with pytest.raises(error, match=r"DrillingParameters\.n must be an integer in \[1, 1,000\]"):
        DrillingParameters(**{**VALID, "n": value})


def test_whole_float_blade_count_is_accepted():
    assert DrillingParameters(**{**VALID, "n": 4.0}).n == 4


def test_non_numbers_are_rejected_with_the_field():
    with pytest.raises(TypeError, match=r"DrillingParameters\.psi must be a real number"):
        DrillingParameters(**{**VALID, "psi": "big"})


def test_replace_validates_and_rejects_unknown_names():
    p = DrillingParameters(**VALID)
    assert p.replace(v0=3.0).v0 == 3.0 and p.v0 == 5.4
    with pytest.raises(ValueError, match="v0"):
        p.replace(v0=-3.0)
    with pytest.raises(TypeError, match="unknown field.*omega"):
        p.replace(omega=3.0)


def test_frozen():
    with pytest.raises(AttributeError):
        DrillingParameters(**VALID).v0 = 1.0


def test_derived_quantities_follow_their_definitions():
    p = DrillingParameters(**VALID)
    root = math.sqrt(4 * 364.76)
    assert p.tau_n0 == pytest.approx(2 * math.pi / 24)
    assert p.sqrt_npsi == pytest.approx(root)
    assert p.eta_bar == pytest.approx(12.0 / root)
    assert p.gamma_bar == pytest.approx(1.9 / root)
    assert p.v0_bar == pytest.approx(5.4 / root)
    assert p.tau_n0_bar == pytest.approx(2 * math.pi / 24 * root)
    # v0 tau_n0 = v0_bar tau_n0_bar: the depth of cut is the same in both time scales (Sec. IV).
    assert p.v0 * p.tau_n0 == pytest.approx(p.v0_bar * p.tau_n0_bar)


def test_default_set_matches_table1_reconstruction():
    p = besselink2016()
    # what the paper's abscissae pin (besselink2016's docstring): rho = 10 and n omega0 = 24
    assert p.rho == 10.0 and p.n * p.omega0 == 24.0
    assert p.beta < 1.0  # a drag bit
    # the reconstruction (besselink2016): tau_n0_bar = 10, eta_bar^2 = 0.1, gamma_bar = 0.05 (Figs. 5-6), psi ~ 364.76.
    assert p.tau_n0_bar == pytest.approx(10.0, rel=1e-12)
    assert p.eta_bar**2 == pytest.approx(0.1, rel=1e-12)
    assert p.gamma_bar == pytest.approx(0.05, rel=1e-12)
    assert p.psi == pytest.approx(364.76, abs=5e-3)
    assert p.eta == pytest.approx(12.079, abs=5e-4)
    assert p.gamma == pytest.approx(1.9099, abs=5e-5)


def test_physical_system_scaling():
    sys = PhysicalDrillingSystem(**PHYSICAL)
    p = sys.scaled()
    t_star = math.sqrt(150.0 / 900.0)
    assert sys.time_scale == pytest.approx(t_star)
    # The scaled nominal delay is the physical one in units of t* (15) vs (6).
    assert p.tau_n0 == pytest.approx(sys.nominal_delay / t_star)
    # The scaled depth of cut v0 tau_n0 is d0 in units of L* (8), (9).
    assert p.v0 * p.tau_n0 == pytest.approx(sys.nominal_depth_of_cut / sys.length_scale)
    # (8): the nominal torque balances cutting and contact torque at depth d0.
    half_na2 = 0.5 * 4 * 0.108**2
    assert (sys.nominal_torque - half_na2 * 1.0 * 0.6 * 1.2e-3 * 6.0e7) / (half_na2 * 5.0e7) == pytest.approx(
        sys.nominal_depth_of_cut
    )
    assert p.rho == pytest.approx(2000.0 / 150.0)
    assert p.beta == pytest.approx(0.6 * 0.6 * 1.0)
    # eta^2/psi = K/(zeta eps a): the ratio of string to bit-rock axial stiffness (16).
    assert p.eta**2 / p.psi == pytest.approx(7.0e5 / (0.6 * 5.0e7 * 0.108))


@pytest.mark.parametrize("changes", [{"V0": -0.01}, {"Omega0": -10.47}, {"V0": -1.0, "Omega0": -10.0}])
def test_physical_system_rejects_negative_speeds_on_construction(changes):
    # both negative give a positive depth of cut 2 pi V0/(n Omega0): each speed is checked itself
    field = next(iter(changes))
    unit = {"V0": "m/s", "Omega0": "rad/s"}[field]
    with pytest.raises(ValueError, match=rf"PhysicalDrillingSystem\.{field} \[{unit}\] must be > 0"):
        PhysicalDrillingSystem(**{**PHYSICAL, **changes})


@pytest.mark.parametrize(
    "field, unit",
    [
        ("M", "kg"),
        ("K", "N/m"),
        ("C", "N m/rad"),
        ("I1", "kg m\\^2"),
        ("I2", "kg m\\^2"),
        ("a", "m"),
        ("eps", "Pa"),
        ("zeta", "-"),
        ("sigma", "Pa"),
        ("l", "m"),
    ],
)
def test_physical_positive_fields(field, unit):
    with pytest.raises(ValueError, match=rf"PhysicalDrillingSystem\.{field} \[{unit}\] must be > 0"):
        PhysicalDrillingSystem(**{**PHYSICAL, field: 0.0})


@pytest.mark.parametrize("field, unit", [("D", "N s/m"), ("mu", "-"), ("xi", "-")])
def test_physical_nonnegative_fields(field, unit):
    with pytest.raises(ValueError, match=rf"PhysicalDrillingSystem\.{field} \[{unit}\] must be >= 0"):
        PhysicalDrillingSystem(**{**PHYSICAL, field: -1.0})


def test_the_scaled_nominal_torque_is_the_si_one_over_the_torque_scale():
    # R0 of (8) in N m over the torque scale C (a torque per radian: the scaled angle is in radians)
    from stickslip_ctrl.rig import example_rig

    rig = example_rig()
    assert rig.params.nominal_torque == pytest.approx(rig.physical.nominal_torque / rig.physical.C, rel=1e-12)
