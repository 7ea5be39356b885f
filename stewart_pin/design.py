"""Design data: frozen, validated dataclasses for everything that defines a platform.

A :class:`Design` gathers

- the joint geometry, either as the paper's semi-regular hexagons (:class:`HexagonGeometry`,
  SPEC §1) or as explicit joint centres (:class:`JointLayout`);
- the moving body (disc + payload) built from simple solids (:class:`MovingBody`);
- the leg bodies (U-joint cross, barrel, rod + piston: :class:`LegBodies`);
- the hydraulic parts (:class:`~stewart_pin.hydraulics.parts.Cylinder`,
  :class:`~stewart_pin.hydraulics.parts.Valve`, :class:`~stewart_pin.hydraulics.parts.Supply`);
- the joint-angle limits (:class:`JointLimits`) and the motion requirements
  (:class:`Requirements`).

Everything is SI (m, kg, s, rad, Pa, V). Design files (TOML) store the same SI values under
the same field names; :meth:`Design.save` and :func:`load_design` round-trip exactly.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import numpy as np
import tomllib

from stewart_pin.errors import DesignError, GeometryError
from stewart_pin.hydraulics.parts import BAR, Cylinder, StribeckFriction, Supply, Valve

__all__ = [
    "STEEL_DENSITY",
    "HexagonGeometry",
    "JointLayout",
    "Solid",
    "MovingBody",
    "BodyInertia",
    "LegBodies",
    "JointLimits",
    "Requirements",
    "Design",
    "paper_design",
    "load_design",
]

STEEL_DENSITY = 7900.0
"""Density of steel used for the paper's payload [kg/m^3] (SPEC §6)."""

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
Points6 = tuple[Vec3, Vec3, Vec3, Vec3, Vec3, Vec3]
DOF_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def _finite(name: str, value: Any, unit: str, *, error: type[DesignError] = DesignError) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise error(f"{name} must be a number [{unit}], got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise error(f"{name} must be finite [{unit}], got {value!r}")
    return value


def _positive(name: str, value: Any, unit: str, *, error: type[DesignError] = DesignError) -> None:
    v = _finite(name, value, unit, error=error)
    if v <= 0.0:
        raise error(f"{name} = {v:g} {unit} must be positive")


def _non_negative(name: str, value: Any, unit: str) -> None:
    v = _finite(name, value, unit)
    if v < 0.0:
        raise DesignError(f"{name} = {v:g} {unit} must not be negative")


def _array(name: str, value: Any, shape: tuple[int, ...], unit: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{name} must be a numeric array of shape {shape} [{unit}]: {exc}") from None
    if a.shape != shape:
        raise DesignError(f"{name} must have shape {shape} [{unit}], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise DesignError(f"{name} must be finite [{unit}], got {a.tolist()}")
    return a


def _tuple(a: np.ndarray) -> Any:
    """Nested tuples of floats from an array (dataclass fields stay hashable and immutable)."""
    if a.ndim == 0:
        return float(a)
    return tuple(_tuple(x) for x in a)


# --------------------------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HexagonGeometry:
    """The paper's semi-regular hexagon geometry (SPEC §1).

    The stub ends ``b_i`` lie on a circle of radius ``base_radius`` and ``t_i`` on one of radius
    ``platform_radius``; the joint centres ``B_i``, ``T_i`` lie on the straight line
    ``b_i t_i`` at the stub lengths from its ends (the neutral pose is collinear). Angles:

    - disc: ``theta_t1 = -theta_s``, ``theta_t2 = +theta_s``, then ``+120 deg`` per pair;
    - base: ``theta_b1 = theta_s - 60 deg``, ``theta_b2 = 60 deg - theta_s``, then ``+120 deg``.

    ``theta_s`` may differ between base and disc (the paper's case shares one value).
    """

    base_radius: float = 0.5
    """r_b: radius of the circle of base stub ends b_i [m]."""
    platform_radius: float = 0.3
    """r_t: radius of the circle of disc stub ends t_i [m]."""
    base_half_angle: float = math.radians(10.0)
    """theta_s on the base, in (0, 60 deg) [rad]."""
    platform_half_angle: float = math.radians(10.0)
    """theta_s on the disc, in (0, 60 deg) [rad]."""
    neutral_height: float = 0.9
    """z_q^0: height of the t_i plane above the B_i plane at the neutral pose [m]."""
    base_stub_length: float = 0.1
    """Length of the base stub b_i -> B_i (universal-joint arm) [m]."""
    platform_stub_length: float = 0.1
    """Length of the disc stub t_i -> T_i (spherical-joint arm) [m]."""

    def __post_init__(self) -> None:
        _positive("base_radius r_b", self.base_radius, "m", error=GeometryError)
        _positive("platform_radius r_t", self.platform_radius, "m", error=GeometryError)
        for name in ("base_half_angle", "platform_half_angle"):
            v = _finite(name, getattr(self, name), "rad", error=GeometryError)
            if not 0.0 < v < math.pi / 3:
                raise GeometryError(
                    f"{name} theta_s = {math.degrees(v):g} deg is outside the open range (0, 60) deg "
                    f"(at 0 or 60 deg two joints of a pair coincide)"
                )
        _positive("neutral_height z_q0", self.neutral_height, "m", error=GeometryError)
        _non_negative("base_stub_length", self.base_stub_length, "m")
        _non_negative("platform_stub_length", self.platform_stub_length, "m")


@dataclass(frozen=True)
class JointLayout:
    """Explicit joint centres, for platforms that are not semi-regular hexagons.

    ``base_points`` are the universal-joint centres ``B_i`` in the world frame; ``platform_points``
    are the spherical-joint centres ``T_i`` in the platform frame. At the neutral pose the
    platform frame sits at ``neutral_position`` (world frame) with the world's orientation, so a
    pose is the platform frame's displacement from there (with the default zero neutral position
    a pose is simply the platform frame's placement in the world).

    Stub directions (for joint angles) default to the neutral leg axes, so both joint angles are
    zero at the neutral pose. ``base_stub_directions`` point from ``b_i`` to ``B_i`` (world);
    ``platform_stub_directions`` point from ``t_i`` to ``T_i`` (platform frame).
    """

    base_points: Points6
    platform_points: Points6
    neutral_position: Vec3 = (0.0, 0.0, 0.0)
    base_stub_directions: Points6 | None = None
    platform_stub_directions: Points6 | None = None

    def __post_init__(self) -> None:
        base = _array("base_points", self.base_points, (6, 3), "m")
        plat = _array("platform_points", self.platform_points, (6, 3), "m")
        p0 = _array("neutral_position", self.neutral_position, (3,), "m")
        object.__setattr__(self, "base_points", _tuple(base))
        object.__setattr__(self, "platform_points", _tuple(plat))
        object.__setattr__(self, "neutral_position", _tuple(p0))
        lengths = np.linalg.norm(p0 + plat - base, axis=1)
        if np.any(lengths <= 1e-9):
            i = int(np.argmin(lengths))
            raise GeometryError(f"leg {i + 1} has zero length at the neutral pose ({lengths[i]:g} m)")
        for name in ("base_stub_directions", "platform_stub_directions"):
            value = getattr(self, name)
            if value is None:
                continue
            d = _array(name, value, (6, 3), "-")
            n = np.linalg.norm(d, axis=1)
            if np.any(n < 1e-12):
                raise GeometryError(f"{name} row {int(np.argmin(n)) + 1} is a zero vector")
            object.__setattr__(self, name, _tuple(d / n[:, None]))


# --------------------------------------------------------------------------------------------
# mass properties
# --------------------------------------------------------------------------------------------

_SHAPES = ("cylinder", "ring", "box", "custom")


@dataclass(frozen=True)
class Solid:
    """A rigid solid of uniform density, or a body given by its mass properties.

    ``shape``:
      - ``"cylinder"``: ``dimensions = (radius, height)``, axis along the body z;
      - ``"ring"``: a thin hoop, ``dimensions = (radius,)``, in the body xy plane;
      - ``"box"``: ``dimensions = (lx, ly, lz)``;
      - ``"custom"``: ``inertia`` (about its own mass centre) given explicitly, no dimensions.

    ``centre`` is the solid's mass centre in the reference frame of the body it belongs to
    (for :class:`MovingBody`: see there) [m]; its axes are that frame's axes.
    """

    name: str
    shape: str
    mass: float
    dimensions: tuple[float, ...] = ()
    centre: Vec3 = (0.0, 0.0, 0.0)
    inertia: Mat3 | None = None

    def __post_init__(self) -> None:
        if self.shape not in _SHAPES:
            raise DesignError(f"solid {self.name!r}: shape {self.shape!r} is not one of {_SHAPES}")
        _non_negative(f"solid {self.name!r} mass", self.mass, "kg")
        dims = tuple(float(d) for d in self.dimensions)
        want = {"cylinder": 2, "ring": 1, "box": 3, "custom": 0}[self.shape]
        if len(dims) != want:
            raise DesignError(
                f"solid {self.name!r} ({self.shape}) needs {want} dimensions [m], got {len(dims)}"
            )
        for d in dims:
            _positive(f"solid {self.name!r} dimension", d, "m")
        object.__setattr__(self, "dimensions", dims)
        object.__setattr__(self, "centre", _tuple(_array(f"solid {self.name!r} centre", self.centre, (3,), "m")))
        if self.shape == "custom":
            if self.inertia is None:
                raise DesignError(f"solid {self.name!r}: a custom solid needs an inertia [kg m^2]")
            inertia = _array(f"solid {self.name!r} inertia", self.inertia, (3, 3), "kg m^2")
            if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * max(1.0, np.abs(inertia).max())):
                raise DesignError(f"solid {self.name!r}: inertia must be symmetric, got {inertia.tolist()}")
            if np.linalg.eigvalsh(inertia).min() < -1e-12 * max(1.0, np.abs(inertia).max()):
                raise DesignError(f"solid {self.name!r}: inertia must be positive semi-definite")
            object.__setattr__(self, "inertia", _tuple(inertia))
        elif self.inertia is not None:
            raise DesignError(f"solid {self.name!r}: only a custom solid takes an explicit inertia")

    @classmethod
    def cylinder(cls, name: str, radius: float, height: float, *, mass: float | None = None,
                 density: float | None = None, centre: Vec3 = (0.0, 0.0, 0.0)) -> Solid:
        """A solid cylinder with its axis along z; give ``mass`` [kg] or ``density`` [kg/m^3]."""
        if (mass is None) == (density is None):
            raise DesignError(f"solid {name!r}: give exactly one of mass [kg] and density [kg/m^3]")
        if mass is None:
            _positive(f"solid {name!r} density", density, "kg/m^3")
            mass = float(density) * math.pi * radius**2 * height
        return cls(name, "cylinder", mass, (radius, height), centre)

    def inertia_about_centre(self) -> np.ndarray:
        """Inertia tensor about the solid's own mass centre, reference-frame axes [kg m^2]."""
        m = self.mass
        if self.shape == "cylinder":
            r, h = self.dimensions
            ixx = m * (3 * r**2 + h**2) / 12.0
            return np.diag([ixx, ixx, m * r**2 / 2.0])
        if self.shape == "ring":
            (r,) = self.dimensions
            return np.diag([m * r**2 / 2.0, m * r**2 / 2.0, m * r**2])
        if self.shape == "box":
            a, b, c = self.dimensions
            return np.diag([m * (b**2 + c**2), m * (a**2 + c**2), m * (a**2 + b**2)]) / 12.0
        return np.array(self.inertia, dtype=float)


def _combine(solids: typing.Iterable[Solid]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], mass centre (3,) [m] and inertia about it (3, 3) [kg m^2] of a set of solids."""
    solids = list(solids)
    mass = sum(s.mass for s in solids)
    if mass <= 0.0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    com = sum(s.mass * np.asarray(s.centre) for s in solids) / mass
    inertia = np.zeros((3, 3))
    for s in solids:
        d = np.asarray(s.centre) - com
        inertia += s.inertia_about_centre() + s.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


@dataclass(frozen=True)
class MovingBody:
    """The moving body (disc, frame and payload) as a set of solids.

    For a :class:`HexagonGeometry` design the solids' centres are given from the disc centre
    ``q`` (the centre of the ``t_i`` circle), z up; the platform frame is then put at the
    combined mass centre ``p`` (the paper's convention). For a :class:`JointLayout` design they
    are given in the platform frame itself.
    """

    solids: tuple[Solid, ...]

    def __post_init__(self) -> None:
        solids = tuple(self.solids)
        if not solids:
            raise DesignError("the moving body needs at least one solid")
        for s in solids:
            if not isinstance(s, Solid):
                raise DesignError(f"moving body solids must be Solid objects, got {type(s).__name__}")
        object.__setattr__(self, "solids", solids)
        if sum(s.mass for s in solids) <= 0.0:
            raise DesignError("the moving body's total mass must be positive [kg]")

    def mass_properties(self) -> tuple[float, np.ndarray, np.ndarray]:
        """``(mass [kg], mass centre (3,) [m], inertia about the mass centre (3, 3) [kg m^2])``
        in the solids' reference frame."""
        return _combine(self.solids)


@dataclass(frozen=True)
class BodyInertia:
    """Mass properties of one rigid leg body in its own frame.

    Attributes:
        mass: [kg].
        com: mass centre in the body frame [m].
        inertia: ``(ixx, iyy, izz)`` principal moments about the mass centre, body axes [kg m^2]
            (leg bodies are axisymmetric about their z axis, so the products of inertia vanish).
    """

    mass: float
    com: Vec3 = (0.0, 0.0, 0.0)
    inertia: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _non_negative("leg body mass", self.mass, "kg")
        object.__setattr__(self, "com", _tuple(_array("leg body com", self.com, (3,), "m")))
        inertia = _array("leg body inertia", self.inertia, (3,), "kg m^2")
        if np.any(inertia < 0.0):
            raise DesignError(f"leg body principal inertias must not be negative, got {inertia.tolist()} kg m^2")
        object.__setattr__(self, "inertia", _tuple(inertia))


@dataclass(frozen=True)
class LegBodies:
    """The moving bodies of one leg (all six legs are alike).

    Frames (all with z along the leg axis, pointing from the base joint to the disc joint):

    - ``cross``: the universal-joint cross, frame at ``B_i`` (turns with the first U axis);
    - ``barrel``: the cylinder barrel with its cap-end clevis, frame at ``B_i``;
    - ``rod``: rod + piston + rod-end eye, frame at ``T_i`` (the spherical-joint centre), so its
      mass centre lies at negative z.

    ``barrel_length``, ``barrel_diameter``, ``rod_length`` and ``rod_diameter`` size the visuals.
    """

    cross: BodyInertia
    barrel: BodyInertia
    rod: BodyInertia
    barrel_length: float
    barrel_diameter: float
    rod_length: float
    rod_diameter: float

    def __post_init__(self) -> None:
        for name in ("barrel_length", "barrel_diameter", "rod_length", "rod_diameter"):
            _positive(f"leg {name}", getattr(self, name), "m")

    @property
    def mass(self) -> float:
        """Moving mass of one leg [kg]."""
        return self.cross.mass + self.barrel.mass + self.rod.mass

    def massless(self) -> LegBodies:
        """The same leg with zero masses and inertias (dimensions kept for the visuals)."""
        zero = BodyInertia(0.0)
        return dataclasses.replace(self, cross=zero, barrel=zero, rod=zero)

    @classmethod
    def for_cylinder(cls, cylinder: Cylinder, *, wall: float = 0.005, cap_length: float = 0.04,
                     head_length: float = 0.04, cross_mass: float = 0.3,
                     density: float = 7850.0) -> LegBodies:
        """Documented defaults for a steel tie-rod cylinder of the given size (not from the paper).

        The barrel is a steel tube (wall ``wall`` [m]) from the base joint centre, ``cap_length``
        of cap end, the stroke and ``head_length`` of head, with both end pieces as solid discs;
        the piston sits ``cap_length`` above ``B_i`` at full retraction, so the rod (piston face
        to ``T_i``) is ``closed_length - cap_length`` long; the piston is ``head_length/2`` thick.
        The cross is a 40 mm steel cube of ``cross_mass`` [kg].

        For the 25/12 mm cylinder with a 0.4 m stroke this gives about 2.7 kg of barrel,
        0.6 kg of rod + piston and 0.3 kg of cross per leg.
        """
        bore, rod_d, stroke = cylinder.bore, cylinder.rod, cylinder.stroke
        outer = bore + 2.0 * wall
        barrel_length = cap_length + stroke + head_length
        rod_length = cylinder.closed_length - cap_length
        if rod_length <= stroke + head_length:
            raise DesignError(
                f"cylinder closed_length {cylinder.closed_length:g} m is too short for its stroke "
                f"{stroke:g} m: the rod must still protrude from the head at full retraction, which "
                f"needs closed_length > stroke + cap + head = {stroke + cap_length + head_length:g} m"
            )
        tube = Solid.cylinder("tube", outer / 2, barrel_length, density=density,
                              centre=(0, 0, barrel_length / 2))
        bore_void = Solid.cylinder("bore", bore / 2, barrel_length - cap_length - head_length,
                                   density=density,
                                   centre=(0, 0, cap_length + (barrel_length - cap_length - head_length) / 2))
        # subtract the bore volume from the tube, keeping the end pieces solid
        m_b, c_b, i_b = _combine([tube])
        m_v, c_v, i_v = _combine([bore_void])
        mass = m_b - m_v
        com = (m_b * c_b - m_v * c_v) / mass
        inertia = (i_b + m_b * _parallel(c_b - com)) - (i_v + m_v * _parallel(c_v - com))
        barrel = BodyInertia(mass, _tuple(com), _tuple(np.diag(inertia)))
        piston_t = head_length / 2
        rod_solids = [
            Solid.cylinder("rod", rod_d / 2, rod_length, density=density, centre=(0, 0, -rod_length / 2)),
            Solid.cylinder("piston", bore / 2, piston_t, density=density,
                           centre=(0, 0, -rod_length - piston_t / 2)),
        ]
        m_r, c_r, i_r = _combine(rod_solids)
        rod = BodyInertia(m_r, _tuple(c_r), _tuple(np.diag(i_r)))
        side = 0.04
        cross = BodyInertia(cross_mass, (0.0, 0.0, 0.0), (cross_mass * side**2 / 6,) * 3)
        return cls(cross, barrel, rod, barrel_length, outer, rod_length, rod_d)


def _parallel(d: np.ndarray) -> np.ndarray:
    return d @ d * np.eye(3) - np.outer(d, d)


# --------------------------------------------------------------------------------------------
# limits and requirements
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class JointLimits:
    """Largest angle between a joint's stub axis and the leg axis [rad] (paper Eq. 6d/6e).

    Defaults are documented assumptions (the paper gives none): 35 deg for both the universal
    joint and the spherical joint (a ball joint, not a plain rod-end bearing).
    """

    universal: float = math.radians(35.0)
    spherical: float = math.radians(35.0)

    def __post_init__(self) -> None:
        for name in ("universal", "spherical"):
            v = _finite(f"{name} joint limit", getattr(self, name), "rad")
            if not 0.0 < v < math.pi:
                raise DesignError(
                    f"{name} joint limit {math.degrees(v):g} deg is outside the open range (0, 180) deg"
                )


@dataclass(frozen=True)
class Requirements:
    """The demanded motion: pose range and rates per DOF (surge, sway, heave, roll, pitch, yaw).

    Attributes:
        pose_min, pose_max: the demanded range from neutral [m, m, m, rad, rad, rad].
        velocity_max: the top rate per DOF [m/s, rad/s].
        acceleration: the acceleration used to reach it per DOF [m/s^2, rad/s^2].
    """

    pose_min: tuple[float, ...] = (-0.05, -0.05, -0.15) + (-math.radians(10.0),) * 3
    pose_max: tuple[float, ...] = (0.05, 0.05, 0.15) + (math.radians(10.0),) * 3
    velocity_max: tuple[float, ...] = (0.3, 0.3, 0.3) + (math.radians(20.0),) * 3
    acceleration: tuple[float, ...] = (3.0, 3.0, 3.0) + (math.radians(200.0),) * 3

    def __post_init__(self) -> None:
        lo = _array("pose_min", self.pose_min, (6,), "m, rad")
        hi = _array("pose_max", self.pose_max, (6,), "m, rad")
        for i, name in enumerate(DOF_NAMES):
            if not lo[i] <= 0.0 <= hi[i]:
                raise DesignError(
                    f"{name} range [{lo[i]:g}, {hi[i]:g}] must contain the neutral pose 0 "
                    f"({'m' if i < 3 else 'rad'})"
                )
            if i >= 3 and max(-lo[i], hi[i]) >= math.pi / 2:
                raise DesignError(f"{name} range [{lo[i]:g}, {hi[i]:g}] rad must stay inside (-90, 90) deg")
        v = _array("velocity_max", self.velocity_max, (6,), "m/s, rad/s")
        a = _array("acceleration", self.acceleration, (6,), "m/s^2, rad/s^2")
        for i, name in enumerate(DOF_NAMES):
            if v[i] < 0.0 or a[i] < 0.0 or (v[i] > 0.0) != (a[i] > 0.0):
                raise DesignError(
                    f"{name} velocity_max {v[i]:g} and acceleration {a[i]:g} must be non-negative "
                    f"and both zero or both positive"
                )
        for name, arr in (("pose_min", lo), ("pose_max", hi), ("velocity_max", v), ("acceleration", a)):
            object.__setattr__(self, name, _tuple(arr))

    @property
    def pose_range(self) -> np.ndarray:
        """``(2, 6)`` array: rows ``pose_min`` and ``pose_max``."""
        return np.array([self.pose_min, self.pose_max])


# --------------------------------------------------------------------------------------------
# the design
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Design:
    """A complete platform design (see the module docstring). Variants: ``dataclasses.replace``."""

    geometry: HexagonGeometry | JointLayout
    moving_body: MovingBody
    legs: LegBodies
    cylinder: Cylinder = field(default_factory=Cylinder)
    valve: Valve = field(default_factory=Valve)
    supply: Supply = field(default_factory=Supply)
    joint_limits: JointLimits = field(default_factory=JointLimits)
    requirements: Requirements = field(default_factory=Requirements)
    name: str = "design"
    assumptions: tuple[str, ...] = ()
    """Human-readable notes on every value that is a default rather than a given."""

    def __post_init__(self) -> None:
        if not isinstance(self.geometry, (HexagonGeometry, JointLayout)):
            raise DesignError(f"geometry must be HexagonGeometry or JointLayout, got {type(self.geometry).__name__}")
        object.__setattr__(self, "assumptions", tuple(str(a) for a in self.assumptions))
        if isinstance(self.geometry, HexagonGeometry):
            # legs must be longer than their two stubs, or the collinear construction folds
            from stewart_pin.geometry import hexagon_joint_centres

            hexagon_joint_centres(self.geometry, self.moving_body)

    def without_leg_mass(self) -> Design:
        """The same design with massless leg bodies (platform-only dynamics)."""
        return dataclasses.replace(self, legs=self.legs.massless(), name=f"{self.name} (massless legs)")

    @classmethod
    def from_joint_centres(cls, base: Any, platform: Any, *, mass: float = 1.0,
                           com: Any = (0.0, 0.0, 0.0), inertia: Any = None,
                           neutral_position: Any = (0.0, 0.0, 0.0),
                           legs: LegBodies | None = None, cylinder: Cylinder | None = None,
                           base_stub_directions: Any = None, platform_stub_directions: Any = None,
                           name: str = "explicit joint centres", **kwargs: Any) -> Design:
        """A design from explicit joint centres.

        Args:
            base: ``(6, 3)`` universal-joint centres ``B_i``, world frame [m].
            platform: ``(6, 3)`` spherical-joint centres ``T_i``, platform frame [m].
            mass: moving-body mass [kg].
            com: its mass centre in the platform frame [m].
            inertia: ``(3, 3)`` inertia about that mass centre, platform axes [kg m^2]
                (zero by default: a point mass).
            neutral_position: the platform frame's origin at the neutral pose, world frame [m];
                zero by default, so a pose is the platform frame's placement in the world.
            legs: leg bodies; massless legs by default.
            cylinder: the cylinder; by default a frictionless one whose stroke spans the mean
                neutral leg length +/- 20 %, so kinematics and dynamics work with just the points.
            base_stub_directions, platform_stub_directions: see :class:`JointLayout`.
            **kwargs: any other :class:`Design` field (valve, supply, requirements, ...).
        """
        layout = JointLayout(_tuple(_array("base", base, (6, 3), "m")),
                             _tuple(_array("platform", platform, (6, 3), "m")),
                             _tuple(_array("neutral_position", neutral_position, (3,), "m")),
                             base_stub_directions, platform_stub_directions)
        inertia = np.zeros((3, 3)) if inertia is None else inertia
        body = MovingBody((Solid("moving body", "custom", float(mass), (), com, inertia),))
        lengths = np.linalg.norm(np.asarray(layout.neutral_position) + np.asarray(layout.platform_points)
                                 - np.asarray(layout.base_points), axis=1)
        if cylinder is None:
            l0 = float(lengths.mean())
            cylinder = Cylinder(stroke=0.4 * l0, closed_length=0.8 * l0, friction=StribeckFriction.none())
        if legs is None:
            legs = _massless_legs_for(cylinder)
        return cls(layout, body, legs, cylinder=cylinder, name=name, **kwargs)

    # -- persistence -------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """A plain nested dict (TOML-ready) of the design, all values SI."""
        return _to_plain(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Design:
        """Inverse of :meth:`to_dict`."""
        return _from_plain(cls, data, "design")

    def save(self, path: str | Path) -> Path:
        """Write the design to a TOML file (SI units); returns the path."""
        import tomli_w

        path = Path(path)
        header = (
            "# stewart-pin design file. All values SI: m, kg, s, rad, Pa, V;\n"
            "# valve flow_coefficient in m^3/(s V sqrt(Pa)), leakage_coefficient in m^3/(s sqrt(Pa)).\n"
        )
        path.write_text(header + tomli_w.dumps(self.to_dict()))
        return path


def _massless_legs_for(cylinder: Cylinder) -> LegBodies:
    zero = BodyInertia(0.0)
    return LegBodies(zero, zero, zero, barrel_length=cylinder.stroke + 0.08,
                     barrel_diameter=cylinder.bore + 0.01,
                     rod_length=cylinder.closed_length - 0.04, rod_diameter=cylinder.rod)


def load_design(path: str | Path) -> Design:
    """Read a design from a TOML file written by :meth:`Design.save` (or by hand)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise DesignError(f"design file {path} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"design file {path} is not valid TOML: {exc}") from None
    return Design.from_dict(data)


# -- generic dataclass <-> plain data -----------------------------------------------------------

_GEOMETRY_KINDS = {"hexagon": HexagonGeometry, "joints": JointLayout}


def _to_plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        out: dict[str, Any] = {}
        if isinstance(obj, (HexagonGeometry, JointLayout)):
            out["kind"] = "hexagon" if isinstance(obj, HexagonGeometry) else "joints"
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                continue  # TOML has no null: absent means None
            out[f.name] = _to_plain(value)
        return out
    if isinstance(obj, tuple):
        return [_to_plain(x) for x in obj]
    if isinstance(obj, float):
        return float(obj)
    return obj


def _from_plain(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        if set(args) == {HexagonGeometry, JointLayout}:
            if not isinstance(value, dict) or value.get("kind") not in _GEOMETRY_KINDS:
                raise DesignError(f"{where}: needs kind = 'hexagon' or 'joints'")
            return _from_plain(_GEOMETRY_KINDS[value["kind"]], value, where)
        return _from_plain(args[0], value, where)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise DesignError(f"{where}: expected a table, got {value!r}")
        hints = typing.get_type_hints(tp)
        names = {f.name for f in dataclasses.fields(tp)}
        unknown = set(value) - names - {"kind"}
        if unknown:
            raise DesignError(f"{where}: unknown keys {sorted(unknown)}; allowed: {sorted(names)}")
        kwargs = {k: _from_plain(hints[k], v, f"{where}.{k}") for k, v in value.items() if k != "kind"}
        try:
            return tp(**kwargs)
        except TypeError as exc:
            raise DesignError(f"{where}: {exc}") from None
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list):
            raise DesignError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_from_plain(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise DesignError(f"{where}: expected {len(args)} entries, got {len(value)}")
        return tuple(_from_plain(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True)))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise DesignError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if tp is str:
        return str(value)
    return value


# --------------------------------------------------------------------------------------------
# the paper's case
# --------------------------------------------------------------------------------------------


def paper_moving_body(disc_radius: float = 0.35) -> MovingBody:
    """Disc + hexagonal frame + payload of SPEC §6, centres from the disc centre ``q``.

    - payload: steel cylinder, 250 kg, radius 0.15 m, density 7900 kg/m^3 (so 0.448 m tall),
      coaxial with the disc, standing on the disc's top face (given);
    - disc: 60 kg steel plate (given), radius ``disc_radius`` = r_t + 0.05 m (assumed), its
      thickness following from the mass (about 20 mm), its mid-plane in the ``t_i`` plane (assumed);
    - hexagonal frame: 30 kg (given), taken as a thin ring of radius r_t in the ``t_i`` plane
      (assumed).
    """
    payload_mass = 250.0
    payload_radius = 0.15
    payload_height = payload_mass / (STEEL_DENSITY * math.pi * payload_radius**2)
    disc_mass = 60.0
    disc_thickness = disc_mass / (STEEL_DENSITY * math.pi * disc_radius**2)
    return MovingBody((
        Solid.cylinder("disc", disc_radius, disc_thickness, mass=disc_mass),
        Solid("hexagonal frame", "ring", 30.0, (0.3,)),
        Solid.cylinder("payload", payload_radius, payload_height, mass=payload_mass,
                       centre=(0.0, 0.0, disc_thickness / 2 + payload_height / 2)),
    ))


def paper_design() -> Design:
    """The paper's platform (SPEC §6) with every value the paper does not give labelled.

    Given by the paper: r_b = 0.5 m, r_t = 0.3 m, z_q0 = 0.9 m, stubs 0.1 m, the payload, disc
    and frame masses, the demanded range and rates (except the angular range), the 25/12 mm
    cylinder, 50 bar supply, 20 % leakage, c_v = 0.27 L/min/(V sqrt(bar)).
    """
    geometry = HexagonGeometry()
    body = paper_moving_body()
    # Stroke and closed length: chosen with this package's range check so that the whole
    # demanded box (every DOF at its extreme at once) is reachable at theta_s = 10 deg
    # (leg lengths 625..1112 mm); the basic motions alone need 708..992 mm.
    stroke = 0.50
    cylinder = Cylinder(bore=0.025, rod=0.012, stroke=stroke, closed_length=0.62)
    assumptions = (
        "theta_s = 10 deg on base and disc (not given in the paper; a design variable)",
        "disc modelled as a steel plate of radius r_t + 0.05 m = 0.35 m, mid-plane in the t_i plane; "
        "hexagonal frame as a thin 30 kg ring of radius r_t in the t_i plane; both move with the payload",
        "payload stands on the disc's top face, coaxial",
        "roll/pitch/yaw range +/-10 deg (lost in the paper's extraction)",
        "angular acceleration 200 deg/s^2 (the extraction is ambiguous between 20 and 200)",
        f"stroke {stroke * 1e3:.0f} mm, closed length {cylinder.closed_length * 1e3:.0f} mm: chosen to reach "
        "the whole demanded box (all six DOF at their extremes together); not given in the paper",
        "leg bodies: steel tube barrel (5 mm wall), 12 mm steel rod, 0.3 kg U-joint cross "
        "(LegBodies.for_cylinder defaults; not in the paper)",
        "joint limits: 35 deg for the universal and the spherical joints (not in the paper)",
        "friction: Stribeck F_s = 150 N, F_c = 100 N, v_s = 0.01 m/s, sigma = 500 N s/m "
        "(placeholders for standard seals; not in the paper)",
        "valve: dead band e0 = 0.5 V, command range +/-10 V (not in the paper)",
        "return pressure 0 bar gauge",
    )
    return Design(
        geometry=geometry,
        moving_body=body,
        legs=LegBodies.for_cylinder(cylinder),
        cylinder=cylinder,
        valve=Valve(),
        supply=Supply(supply_pressure=50.0 * BAR, return_pressure=0.0),
        joint_limits=JointLimits(),
        requirements=Requirements(),
        name="Bose et al. 2013 (iNaCoMM) platform",
        assumptions=assumptions,
    )
