"""One pipeline: design + trajectory -> kinematics -> dynamics -> hydraulics -> an evaluation.

:func:`evaluate` runs every stage on a :class:`~stewart_pin.trajectory.Trajectory` and returns an
:class:`Evaluation` holding every time history (leg lengths, piston speeds, actuator and friction
forces, chamber pressures, flows, commands, pump flow) and the feasibility findings: which leg,
when, which limit and by how much. An infeasible sample is reported, never raised: the rest of the
trajectory is still evaluated.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from stewart_pin.design import Design
from stewart_pin.dynamics import InverseDynamicsResult
from stewart_pin.errors import InputError
from stewart_pin.hydraulics.parts import BAR, LPM
from stewart_pin.hydraulics.solve import HydraulicState, solve_chamber_pressures
from stewart_pin.trajectory import Trajectory

__all__ = ["Finding", "Evaluation", "evaluate", "LIMITS"]

LIMITS = (
    "leg shorter than the cylinder's closed length",
    "leg longer than closed length + stroke",
    "universal joint angle over its limit",
    "spherical joint angle over its limit",
    "command saturation",
    "pressure above supply",
    "pressure below return (cavitation)",
    "near-singular configuration",
    "supply pressure above the cylinder's rating",
)
"""Every limit an evaluation checks, in report order."""

_EDGE_UNITS = {"m": (1e3, "mm"), "rad": (180.0 / np.pi, "deg"), "Pa": (1.0 / BAR, "bar"), "V": (1.0, "V"),
               "-": (1.0, "")}


@dataclass(frozen=True)
class Finding:
    """One limit violated by one leg during a motion (all samples of that leg and limit together).

    Attributes:
        limit: one of :data:`LIMITS`.
        leg: leg number 1..6 (0 for the platform as a whole).
        samples: how many samples violate it.
        first_time: when it is first violated [s].
        worst_time: when it is violated the most [s].
        worst_excess: by how much, at ``worst_time``, in ``unit`` (SI: m, rad, V, Pa, or - for a
            condition number above its bound).
        unit: the SI unit of ``worst_excess``.
    """

    limit: str
    leg: int
    samples: int
    first_time: float
    worst_time: float
    worst_excess: float
    unit: str

    def __str__(self) -> str:
        scale, unit = _EDGE_UNITS[self.unit]
        who = f"leg {self.leg}" if self.leg else "platform"
        return (f"{who}: {self.limit} by {self.worst_excess * scale:.4g} {unit} at t = {self.worst_time:.3f} s "
                f"({self.samples} samples from t = {self.first_time:.3f} s)").replace("  ", " ")


def _findings_from_margin(limit: str, margin: np.ndarray, time: np.ndarray, unit: str) -> list[Finding]:
    """Findings from a margin array ``(n, 6)`` or ``(n,)`` that is negative where the limit is violated."""
    out = []
    margin = margin if margin.ndim == 2 else margin[:, None]
    for col in range(margin.shape[1]):
        m = margin[:, col]
        bad = m < 0.0
        if not bad.any():
            continue
        worst = int(np.argmin(m))
        out.append(Finding(limit, col + 1 if margin.shape[1] == 6 else 0, int(bad.sum()),
                           float(time[np.argmax(bad)]), float(time[worst]), float(-m[worst]), unit))
    return out


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Every time history of a design on a trajectory (SI), plus the findings.

    Arrays are ``(n,)`` over samples or ``(n, 6)`` over samples and legs (leg ``i`` is column
    ``i - 1``). Signs: a positive speed or force extends the leg; flows are positive in the
    direction the valve model defines (``q_bottom`` into the bottom chamber, ``q_top`` out of the
    top chamber, ``q_supply`` from the pump line).
    """

    design: Design
    trajectory: Trajectory
    dynamics: InverseDynamicsResult
    hydraulics: HydraulicState
    base_joint_angles: np.ndarray
    platform_joint_angles: np.ndarray
    max_condition: float
    findings: list[Finding] = field(default_factory=list)

    # -- time histories ------------------------------------------------------------------------

    @property
    def time(self) -> np.ndarray:
        """``(n,)`` [s]."""
        return self.trajectory.time

    @property
    def leg_lengths(self) -> np.ndarray:
        """``(n, 6)`` joint-centre distances ``B_i T_i`` [m]."""
        return self.dynamics.leg_lengths

    @property
    def piston_positions(self) -> np.ndarray:
        """``(n, 6)`` piston positions from full retraction ``l - closed_length`` [m]."""
        return self.leg_lengths - self.design.cylinder.closed_length

    @property
    def leg_speeds(self) -> np.ndarray:
        """``(n, 6)`` [m/s]."""
        return self.dynamics.leg_speeds

    @property
    def actuator_forces(self) -> np.ndarray:
        """``(n, 6)`` forces the cylinders must give to the mechanism [N]."""
        return self.dynamics.actuator_forces

    @property
    def friction(self) -> np.ndarray:
        """``(n, 6)`` seal friction the chambers overcome in addition [N]."""
        return self.hydraulics.friction

    @property
    def p_bottom(self) -> np.ndarray:
        """``(n, 6)`` bottom (cap-end) chamber pressures [Pa, gauge]."""
        return self.hydraulics.p_bottom

    @property
    def p_top(self) -> np.ndarray:
        """``(n, 6)`` top (rod-end) chamber pressures [Pa, gauge]."""
        return self.hydraulics.p_top

    @property
    def command(self) -> np.ndarray:
        """``(n, 6)`` valve commands [V]."""
        return self.hydraulics.command

    @property
    def q_bottom(self) -> np.ndarray:
        """``(n, 6)`` net flow into the bottom chamber [m^3/s]."""
        return self.hydraulics.q_bottom

    @property
    def q_top(self) -> np.ndarray:
        """``(n, 6)`` net flow out of the top chamber [m^3/s]."""
        return self.hydraulics.q_top

    @property
    def q_supply(self) -> np.ndarray:
        """``(n, 6)`` flow each valve draws from the pump line [m^3/s]."""
        return self.hydraulics.q_supply

    @functools.cached_property
    def q_pump(self) -> np.ndarray:
        """``(n,)`` pump discharge ``Q(t) = sum_i q_s,i`` [m^3/s] (SPEC §5)."""
        return self.q_supply.sum(axis=1)

    @functools.cached_property
    def q_demand(self) -> np.ndarray:
        """``(n,)`` the cylinders' own kinematic demand on the pump, without leakage [m^3/s]:
        ``sum_i A_b v_i`` for extending legs plus ``A_t |v_i|`` for retracting ones."""
        cyl = self.design.cylinder
        v = self.leg_speeds
        return np.where(v > 0, cyl.bore_area * v, -cyl.annulus_area * v).sum(axis=1)

    @functools.cached_property
    def hydraulic_power(self) -> np.ndarray:
        """``(n,)`` power the pump delivers at the supply pressure ``p_p Q(t)`` [W]."""
        return self.design.supply.supply_pressure * self.q_pump

    @property
    def feasible(self) -> bool:
        """True when no limit is violated anywhere on the trajectory."""
        return not self.findings

    # -- margins and peaks ---------------------------------------------------------------------

    @functools.cached_property
    def margins(self) -> dict[str, tuple[float, str]]:
        """Smallest margin to each limit over the motion, ``{name: (value, SI unit)}``;
        negative means violated."""
        cyl, lim, hyd = self.design.cylinder, self.design.joint_limits, self.hydraulics
        return {
            "stroke, retracted end": (float((self.leg_lengths - cyl.min_length).min()), "m"),
            "stroke, extended end": (float((cyl.max_length - self.leg_lengths).min()), "m"),
            "universal joint angle": (float((lim.universal - self.base_joint_angles).min()), "rad"),
            "spherical joint angle": (float((lim.spherical - self.platform_joint_angles).min()), "rad"),
            "command": (float(hyd.margins.command.min()), "V"),
            "supply pressure": (float(hyd.margins.supply.min()), "Pa"),
            "cavitation (return pressure)": (float(hyd.margins.cavitation.min()), "Pa"),
        }

    def peaks(self) -> dict[str, float]:
        """Peak values over the motion, SI (the report converts them)."""
        return {
            "stroke_used": float(np.ptp(self.leg_lengths, axis=0).max()),
            "max_universal_angle": float(self.base_joint_angles.max()),
            "max_spherical_angle": float(self.platform_joint_angles.max()),
            "peak_force": float(np.abs(self.actuator_forces).max()),
            "peak_friction": float(np.abs(self.friction).max()),
            "peak_p_bottom": float(self.p_bottom.max()),
            "peak_p_top": float(self.p_top.max()),
            "min_pressure": float(min(self.p_bottom.min(), self.p_top.min())),
            "peak_command": float(np.abs(self.command).max()),
            "peak_pump_flow": float(self.q_pump.max()),
            "peak_demand_flow": float(self.q_demand.max()),
            "peak_hydraulic_power": float(self.hydraulic_power.max()),
            "peak_speed": float(np.abs(self.leg_speeds).max()),
            "worst_condition": float(self.dynamics.statics_condition.max()),
        }

    def summary(self) -> str:
        """A few lines in engineering units."""
        p = self.peaks()
        lines = [
            f"{self.trajectory.name}: {len(self.time)} samples over {self.time[-1]:.3f} s",
            f"  stroke used {p['stroke_used'] * 1e3:.1f} mm, peak force {p['peak_force']:.0f} N, "
            f"pressures up to {max(p['peak_p_bottom'], p['peak_p_top']) / BAR:.1f} bar, "
            f"peak command {p['peak_command']:.2f} V, peak pump flow {p['peak_pump_flow'] / LPM:.2f} L/min "
            f"(cylinder demand alone {p['peak_demand_flow'] / LPM:.2f} L/min)",
            "  feasible" if self.feasible else f"  {len(self.findings)} finding(s):",
        ]
        lines += [f"    - {f}" for f in self.findings]
        return "\n".join(lines)


def evaluate(platform, trajectory: Trajectory, *, max_condition: float = 1.0e3) -> Evaluation:
    """Evaluate a platform on a trajectory through every stage.

    Args:
        platform: a :class:`~stewart_pin.model.StewartPlatform` (or a
            :class:`~stewart_pin.design.Design`, for which one is built).
        trajectory: poses, velocities and accelerations in the SPEC §2 frames.
        max_condition: samples whose statics condition number exceeds this are reported as
            near-singular (their forces are still computed).
    """
    if not isinstance(trajectory, Trajectory):
        raise InputError(f"evaluate needs a Trajectory (see stewart_pin.trajectory), got {type(trajectory).__name__}")
    if isinstance(platform, Design):
        from stewart_pin.model import StewartPlatform

        platform = StewartPlatform(platform)
    design = platform.design
    dyn = platform.inverse_dynamics(trajectory.poses, trajectory.velocities, trajectory.accelerations,
                                    check_stroke=False)
    ik = dyn.rates.kinematics
    hyd = solve_chamber_pressures(dyn.actuator_forces, dyn.leg_speeds, design.cylinder, design.valve, design.supply)
    time = trajectory.time
    cyl, lim = design.cylinder, design.joint_limits
    base_angles, plat_angles = ik.base_joint_angles, ik.platform_joint_angles
    findings: list[Finding] = []
    findings += _findings_from_margin(LIMITS[0], dyn.leg_lengths - cyl.min_length, time, "m")
    findings += _findings_from_margin(LIMITS[1], cyl.max_length - dyn.leg_lengths, time, "m")
    findings += _findings_from_margin(LIMITS[2], lim.universal - base_angles, time, "rad")
    findings += _findings_from_margin(LIMITS[3], lim.spherical - plat_angles, time, "rad")
    findings += _findings_from_margin(LIMITS[4], hyd.margins.command, time, "V")
    findings += _findings_from_margin(LIMITS[5], hyd.margins.supply, time, "Pa")
    findings += _findings_from_margin(LIMITS[6], hyd.margins.cavitation, time, "Pa")
    findings += _findings_from_margin(LIMITS[7], max_condition - dyn.statics_condition, time, "-")
    over_rating = design.supply.supply_pressure - cyl.pressure_rating
    if over_rating > 0:
        findings.append(Finding(LIMITS[8], 0, len(time), float(time[0]), float(time[0]), float(over_rating), "Pa"))
    return Evaluation(design, trajectory, dyn, hyd, base_angles, plat_angles, max_condition, findings)
