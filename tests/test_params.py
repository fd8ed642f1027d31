"""VehicleParams: the report's values and formulas, and clear errors on bad input."""

import dataclasses
import math

import pytest

from agv.params import DESCRIPTIONS, VehicleParams


def test_defaults_are_the_reports_forklift():
    p = VehicleParams()
    report = dict(Mv=352, ma=26, mp=17, Lv=2.236, L=1.53, d=0.425, f=0.366)
    report |= dict(ra=0.23, rp=0.19, sa=0.178, sp=0.127)
    for name, value in report.items():
        assert getattr(p, name) == value, name


def test_derived_quantities_follow_the_reports_formulas():
    # Muletto_parametri.m, lines 15 and 20-24, typed from the report.
    p = VehicleParams()
    Mv, ma, mp, Lv, L, d, f = 352, 26, 17, 2.236, 1.53, 0.425, 0.366
    ra, rp, sa, sp = 0.23, 0.19, 0.178, 0.127
    l = (L * mp + 0.5 * (Lv - f) * Mv) / (mp + 2 * ma + Mv)  # noqa: E741
    Iaz = 0.5 * ma * ra**2
    Ipz = 0.5 * mp * rp**2
    Iay = 0.5 * Iaz + 1 / 12 * ma * sa**2
    Ipy = 0.5 * Ipz + 1 / 12 * ma * sp**2  # sic: ma, the report's quirk
    Igz = 1 / 12 * Mv * ((2 * d) ** 2 + Lv**2)
    a = Mv + mp + 2 * ma + 2 * Iay / ra**2
    b = 0.5 * (
        Mv * l**2 + mp * L**2 + 2 * ma * d**2 + Igz + Ipz + 2 * Iaz + 2 * Iay * (d / ra) ** 2
    )
    c = Mv * l + mp * L
    expected = dict(l=l, Iaz=Iaz, Ipz=Ipz, Iay=Iay, Ipy=Ipy, Igz=Igz, a=a, b=b, c=c)
    for name, value in expected.items():
        assert math.isclose(getattr(p, name), value, rel_tol=1e-14), name


def test_disc_inertias_are_those_of_a_solid_cylinder():
    p = VehicleParams(wheel_inertia="disc")
    assert math.isclose(p.Iay, 0.5 * 26 * 0.23**2)
    assert math.isclose(p.Ipy, 0.5 * 17 * 0.19**2)
    assert math.isclose(p.Iaz, 26 * 0.23**2 / 4 + 26 * 0.178**2 / 12)
    assert math.isclose(p.Ipz, 17 * 0.19**2 / 4 + 17 * 0.127**2 / 12)
    # The spin inertia of a disc is larger than the one about a diameter when r > s / sqrt(3).
    assert p.Ipy > p.Ipz and p.Iay > p.Iaz


def test_the_report_puts_the_chassis_at_the_whole_vehicles_centre_of_mass():
    # l is the centre of mass of chassis and wheels; the report's b and c use it for the
    # chassis alone, so total mass times l differs from c (the first moment of mass).
    p = VehicleParams()
    assert p.lG == p.l
    assert p.total_mass * p.l == pytest.approx(355.13, abs=1e-9)
    assert p.c == pytest.approx(p.Mv * p.l + p.mp * p.L)
    assert abs(p.c - p.total_mass * p.l) > 30


def test_chassis_at_its_own_centre_makes_c_the_first_moment_of_the_whole_mass():
    report, own = VehicleParams(), VehicleParams(chassis_position="own-centre")
    assert own.lG == pytest.approx((own.Lv - own.f) / 2)
    assert own.l == report.l  # the vehicle's centre of mass does not move
    # c = sum of mass times distance: front wheels at 0, rear wheel at L, chassis at lG.
    assert own.c == pytest.approx(own.total_mass * own.l, rel=1e-14)
    # b grows by Mv (lG^2 - l^2) / 2, every other term unchanged.
    assert own.b - report.b == pytest.approx(own.Mv * (own.lG**2 - report.l**2) / 2, rel=1e-12)
    assert own.a == report.a


def test_unknown_chassis_position_is_rejected():
    with pytest.raises(ValueError, match="chassis_position"):
        VehicleParams(chassis_position="middle")  # type: ignore[arg-type]


def test_centre_of_mass_lies_between_front_axle_and_rear_wheel():
    p = VehicleParams()
    assert 0 < p.l < p.L


def test_params_are_frozen_and_hashable():
    p = VehicleParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.Mv = 1.0  # type: ignore[misc]
    assert hash(p) == hash(VehicleParams())


@pytest.mark.parametrize("name", ["Mv", "ma", "mp", "Lv", "L", "d", "ra", "rp", "sa", "sp"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_masses_and_lengths_are_rejected(name, value):
    with pytest.raises(ValueError, match=name):
        VehicleParams(**{name: value})


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_values_are_rejected(value):
    with pytest.raises(ValueError, match="Mv"):
        VehicleParams(Mv=value)


def test_wrong_types_are_rejected():
    with pytest.raises(TypeError, match="Mv"):
        VehicleParams(Mv="352")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="L"):
        VehicleParams(L=True)  # type: ignore[arg-type]


def test_geometry_that_does_not_fit_is_rejected():
    with pytest.raises(ValueError, match="f must be non-negative"):
        VehicleParams(f=-0.1)
    with pytest.raises(ValueError, match="f must be shorter"):
        VehicleParams(f=3.0)
    with pytest.raises(ValueError, match="L must fit"):
        VehicleParams(L=2.0)


def test_unknown_inertia_convention_is_rejected():
    with pytest.raises(ValueError, match="wheel_inertia"):
        VehicleParams(wheel_inertia="hoop")  # type: ignore[arg-type]


def test_every_parameter_and_derived_quantity_is_described():
    p = VehicleParams()
    names = {f.name for f in dataclasses.fields(p)} - {"wheel_inertia", "chassis_position"}
    names |= {"l", "lG", "Iaz", "Ipz", "Iay", "Ipy", "Igz", "a", "b", "c"}
    assert set(DESCRIPTIONS) == names
    assert all(getattr(p, name) > 0 for name in DESCRIPTIONS)
