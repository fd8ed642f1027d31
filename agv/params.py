"""Geometric and inertial parameters of the forklift.

The defaults are the report's ``Muletto_parametri.m``, modelled on a CESAB BLITZ 420.
The report's formulas are kept as they are, including two that look wrong (see the
"Checks on the report" page of the book):

* ``Ipy`` uses ``ma``, the mass of a *front* wheel, for the rear wheel;
* the disc formula ``0.5 m r^2`` (the inertia of a disc about its spin axis) is given to
  the yaw inertias ``Iaz`` and ``Ipz``, while the equations use ``Iay`` and ``Ipy`` where
  the spin inertias belong.

``wheel_inertia="disc"`` swaps in the textbook inertias of a solid disc instead, so that
the effect of those choices can be measured.

A third inconsistency concerns where the chassis sits. The report's ``l`` is the centre of
mass of the whole vehicle, wheels included, yet its ``b`` and ``c`` put the chassis mass
``Mv`` there (``Mv*l^2``, ``Mv*l``), as if the chassis's own centre were at ``l``. A uniform
chassis has its centre half-way along it, ``(Lv - f) / 2`` behind the front axle.
``chassis_position="own-centre"`` puts it there, which makes ``c`` the first moment of the
whole vehicle's mass, ``total_mass * l``, as its name says.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from agv._checks import positive, real

WheelInertia = Literal["report", "disc"]
ChassisPosition = Literal["report", "own-centre"]
_WHEEL_INERTIAS = ("report", "disc")
_CHASSIS_POSITIONS = ("report", "own-centre")

#: Symbol (LaTeX), unit and meaning of every parameter and derived quantity, by name.
DESCRIPTIONS = {
    "Mv": ("M_V", "kg", "chassis mass"),
    "ma": ("m_A", "kg", "mass of one front wheel"),
    "mp": ("m_P", "kg", "mass of the rear wheel"),
    "Lv": ("L_V", "m", "vehicle length"),
    "L": ("L", "m", "wheelbase"),
    "d": ("d", "m", "half track"),
    "f": ("L_f", "m", "front of the vehicle to the front axle"),
    "ra": ("r_A", "m", "front wheel radius"),
    "rp": ("r_P", "m", "rear wheel radius"),
    "sa": ("s_A", "m", "front wheel width"),
    "sp": ("s_P", "m", "rear wheel width"),
    "l": ("l", "m", "centre of mass of the whole vehicle, behind the front axle"),
    "lG": ("l_G", "m", "centre of the chassis mass in b and c, behind the front axle"),
    "Iaz": ("I_{Az}", "kg m²", "front wheel, vertical axis"),
    "Ipz": ("I_{Pz}", "kg m²", "rear wheel, vertical axis"),
    "Iay": ("I_{Ay}", "kg m²", "front wheel, axle"),
    "Ipy": ("I_{Py}", "kg m²", "rear wheel, axle"),
    "Igz": ("I_{Gz}", "kg m²", "chassis, vertical axis"),
    "a": ("a", "kg", "effective translating mass"),
    "b": ("b", "kg m²", "half the yaw inertia about the front axle"),
    "c": ("c", "kg m", "first moment of mass about the front axle"),
}

_POSITIVE_FIELDS = ("Mv", "ma", "mp", "Lv", "L", "d", "ra", "rp", "sa", "sp")
_NONNEGATIVE_FIELDS = ("f",)


@dataclass(frozen=True)
class VehicleParams:
    """Parameters of the three-wheeled AGV.

    Lengths in metres, masses in kilograms, inertias in kg m^2.

    Parameters
    ----------
    Mv : float
        Chassis mass.
    ma : float
        Mass of one front (idle) wheel.
    mp : float
        Mass of the rear (steered and driven) wheel.
    Lv : float
        Vehicle length.
    L : float
        Wheelbase: front axle to rear wheel.
    d : float
        Half track: vehicle axis to each front wheel.
    f : float
        Distance from the front of the vehicle to the front axle.
    ra, rp : float
        Front and rear wheel radius.
    sa, sp : float
        Front and rear wheel width.
    wheel_inertia : {"report", "disc"}
        ``"report"`` keeps the report's inertia formulas; ``"disc"`` uses those of a solid
        disc (spin ``m r^2 / 2``, about a diameter ``m r^2 / 4 + m s^2 / 12``), with each
        wheel's own mass.
    chassis_position : {"report", "own-centre"}
        Where ``b`` and ``c`` put the chassis mass (:attr:`lG`): ``"report"`` at the whole
        vehicle's centre of mass ``l``, as the report does; ``"own-centre"`` at the
        chassis's own centre, ``(Lv - f) / 2`` behind the front axle.

    Raises
    ------
    ValueError
        If a mass or length is not a finite positive number, if ``f`` is negative, if the
        wheelbase (and with it the centre of mass) does not fit inside the vehicle, or if
        ``wheel_inertia`` or ``chassis_position`` is not one of its choices.
    """

    Mv: float = 352.0
    ma: float = 26.0
    mp: float = 17.0
    Lv: float = 2.236
    L: float = 1.53
    d: float = 0.425
    f: float = 0.366
    ra: float = 0.23
    rp: float = 0.19
    sa: float = 0.178
    sp: float = 0.127
    wheel_inertia: WheelInertia = "report"
    chassis_position: ChassisPosition = "report"

    def __post_init__(self) -> None:
        for name in _POSITIVE_FIELDS:
            positive(getattr(self, name), name)
        for name in _NONNEGATIVE_FIELDS:
            if real(getattr(self, name), name) < 0:
                raise ValueError(f"{name} must be non-negative, got {getattr(self, name)}")
        for name, choices in (
            ("wheel_inertia", _WHEEL_INERTIAS),
            ("chassis_position", _CHASSIS_POSITIONS),
        ):
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} must be one of {choices}, got {getattr(self, name)!r}")
        if self.f >= self.Lv:
            raise ValueError(f"f must be shorter than the vehicle length Lv, got f={self.f}")
        if self.f + self.L > self.Lv:
            # l is a mass-weighted mean of 0 (front wheels), L (rear wheel) and
            # (Lv - f) / 2 (chassis), so this also keeps the centre of mass inside.
            raise ValueError(
                f"L must fit behind the front axle inside the vehicle (f + L <= Lv), got L={self.L}"
            )

    @property
    def total_mass(self) -> float:
        """Mass of chassis and three wheels, kg."""
        return self.Mv + self.mp + 2 * self.ma

    @property
    def l(self) -> float:  # noqa: E743 - the report's name
        """Centre of mass behind the front axle, m (report: ``l``)."""
        return (self.L * self.mp + 0.5 * (self.Lv - self.f) * self.Mv) / self.total_mass

    @property
    def lG(self) -> float:
        """Where ``b`` and ``c`` put the chassis mass ``Mv``, behind the front axle, m.

        The report's ``l`` by default; the chassis's own centre ``(Lv - f) / 2`` with
        ``chassis_position="own-centre"``.
        """
        if self.chassis_position == "own-centre":
            return 0.5 * (self.Lv - self.f)
        return self.l

    @property
    def Iaz(self) -> float:
        """Front wheel inertia about its vertical (yaw) axis."""
        if self.wheel_inertia == "disc":
            return _disc_diameter_inertia(self.ma, self.ra, self.sa)
        return 0.5 * self.ma * self.ra**2

    @property
    def Ipz(self) -> float:
        """Rear wheel inertia about its vertical (steering) axis."""
        if self.wheel_inertia == "disc":
            return _disc_diameter_inertia(self.mp, self.rp, self.sp)
        return 0.5 * self.mp * self.rp**2

    @property
    def Iay(self) -> float:
        """Front wheel inertia about its axle (spin axis)."""
        if self.wheel_inertia == "disc":
            return 0.5 * self.ma * self.ra**2
        return 0.5 * self.Iaz + self.ma * self.sa**2 / 12

    @property
    def Ipy(self) -> float:
        """Rear wheel inertia about its axle (spin axis); the report uses ``ma`` here."""
        if self.wheel_inertia == "disc":
            return 0.5 * self.mp * self.rp**2
        return 0.5 * self.Ipz + self.ma * self.sp**2 / 12

    @property
    def Igz(self) -> float:
        """Chassis inertia about the vertical axis through its centre of mass."""
        return self.Mv * ((2 * self.d) ** 2 + self.Lv**2) / 12

    @property
    def a(self) -> float:
        """Effective translating mass, kg: ``Mv + mp + 2 ma + 2 Iay / ra^2``."""
        return self.total_mass + 2 * self.Iay / self.ra**2

    @property
    def b(self) -> float:
        """Half the effective yaw inertia about the front axle midpoint, kg m^2."""
        return 0.5 * (
            self.Mv * self.lG**2
            + self.mp * self.L**2
            + 2 * self.ma * self.d**2
            + self.Igz
            + self.Ipz
            + 2 * self.Iaz
            + 2 * self.Iay * (self.d / self.ra) ** 2
        )

    @property
    def c(self) -> float:
        """First moment of mass about the front axle, kg m: ``Mv lG + mp L``."""
        return self.Mv * self.lG + self.mp * self.L

    def primitive_values(self) -> dict[str, float]:
        """The values of the symbols used by :mod:`agv.symbolic`, by name."""
        names = ("Mv", "ma", "mp", "L", "d", "lG", "ra", "rp", "Iaz", "Ipz", "Iay", "Ipy", "Igz")
        return {name: float(getattr(self, name)) for name in names}


def _disc_diameter_inertia(mass: float, radius: float, width: float) -> float:
    """Inertia of a solid cylinder about a diameter through its centre."""
    return mass * radius**2 / 4 + mass * width**2 / 12
