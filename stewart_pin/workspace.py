"""Range check: does a design reach the demanded pose range (SPEC §3, issue "range check")?

The demanded range is a box in the 6-D pose space. Extremes of leg length and joint angle
need not sit at the box's corners, so the box is sampled densely: the full 3^6 grid (corners,
edge midpoints, face centres, the centre), a low-discrepancy (Sobol) fill of the interior, and
the box's surface (one coordinate pinned at a bound, the rest Sobol).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from stewart_pin.design import Requirements

__all__ = ["sample_pose_range", "RangeFinding", "RangeCheck", "check_range"]


def sample_pose_range(requirements: Requirements, *, interior: int = 8192, surface: int = 4096,
                      seed: int = 0, axes_only: bool = False) -> np.ndarray:
    """Poses ``(M, 6)`` that sample the demanded range.

    Args:
        requirements: the demanded range (``pose_min``, ``pose_max``).
        interior: number of Sobol points inside the box (rounded up to a power of two).
        surface: number of Sobol points on the box's faces (split over the 12 faces).
        seed: seed of the scrambled Sobol sequences (results are reproducible).
        axes_only: sample only the basic motions (one DOF at a time, 101 points per DOF) instead
            of the whole box: what the paper's basic motions visit.
    """
    lo, hi = np.asarray(requirements.pose_min), np.asarray(requirements.pose_max)
    if axes_only:
        s = np.linspace(0.0, 1.0, 101)
        poses = np.zeros((6 * s.size, 6))
        for j in range(6):
            poses[j * s.size:(j + 1) * s.size, j] = lo[j] + s * (hi[j] - lo[j])
        return poses
    grid = np.stack(np.meshgrid(*[np.array([lo[j], 0.0, hi[j]]) for j in range(6)], indexing="ij"), -1)
    parts = [grid.reshape(-1, 6)]
    if interior > 0:
        m = int(np.ceil(np.log2(interior)))
        u = qmc.Sobol(6, scramble=True, seed=seed).random_base2(m)
        parts.append(lo + u * (hi - lo))
    if surface > 0:
        per_face = max(1, surface // 12)
        m = int(np.ceil(np.log2(per_face)))
        u = qmc.Sobol(6, scramble=True, seed=seed + 1).random_base2(m)
        for j in range(6):
            for bound in (lo[j], hi[j]):
                face = lo + u * (hi - lo)
                face[:, j] = bound
                parts.append(face)
    return np.concatenate(parts)


@dataclass(frozen=True)
class RangeFinding:
    """One violated constraint: ``what`` of leg ``leg`` (1-based) at ``pose`` exceeds ``limit``."""

    what: str
    leg: int
    pose: tuple[float, ...]
    value: float
    limit: float
    unit: str

    def __str__(self) -> str:
        scale, unit = {"m": (1e3, "mm"), "rad": (180.0 / np.pi, "deg")}.get(self.unit, (1.0, self.unit))
        pose = ", ".join(f"{v * (1e3 if j < 3 else 180.0 / np.pi):+.1f}" for j, v in enumerate(self.pose))
        who = f"leg {self.leg}" if self.leg else "platform"
        return (f"{who}: {self.what} {self.value * scale:.4g} {unit} beyond the limit "
                f"{self.limit * scale:.4g} {unit} (by {abs(self.value - self.limit) * scale:.3g} {unit}) "
                f"at pose ({pose}) [mm, mm, mm, deg, deg, deg]")


@dataclass(frozen=True, eq=False)
class RangeCheck:
    """Result of :func:`check_range` (SI: m, rad).

    Attributes:
        poses: ``(M, 6)`` the sampled poses.
        min_lengths, max_lengths: ``(6,)`` extreme leg lengths per leg [m].
        strokes_needed: ``(6,)`` ``max - min`` per leg [m].
        max_base_angles, max_platform_angles: ``(6,)`` largest universal / spherical joint
            angle per leg [rad].
        worst_condition: largest scaled Jacobian condition number over the samples, and
            ``worst_condition_pose`` where it occurs.
        findings: every violated limit (leg too short for the cylinder's closed length, too long
            for its stroke, joint angle over its limit, conditioning over ``max_condition``),
            reported once per leg and limit at its worst sample.
    """

    poses: np.ndarray
    min_lengths: np.ndarray
    max_lengths: np.ndarray
    strokes_needed: np.ndarray
    max_base_angles: np.ndarray
    max_platform_angles: np.ndarray
    worst_condition: float
    worst_condition_pose: np.ndarray
    cylinder_min_length: float
    cylinder_max_length: float
    cylinder_stroke: float
    universal_limit: float
    spherical_limit: float
    max_condition: float
    findings: list[RangeFinding] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when the whole sampled range is reachable within every limit."""
        return not self.findings

    @property
    def stroke_needed(self) -> float:
        """Largest stroke any leg needs [m]."""
        return float(self.strokes_needed.max())

    @property
    def length_span(self) -> float:
        """Stroke a cylinder would need to serve every leg with one closed length [m]."""
        return float(self.max_lengths.max() - self.min_lengths.min())

    def summary(self) -> str:
        """A short human-readable account (edge units: mm, deg)."""
        lines = [
            f"sampled poses: {len(self.poses)}",
            f"leg length: {self.min_lengths.min() * 1e3:.1f} .. {self.max_lengths.max() * 1e3:.1f} mm "
            f"(cylinder {self.cylinder_min_length * 1e3:.1f} .. {self.cylinder_max_length * 1e3:.1f} mm)",
            f"stroke needed: {self.stroke_needed * 1e3:.1f} mm per leg "
            f"(cylinder stroke {self.cylinder_stroke * 1e3:.1f} mm)",
            f"universal joint angle max: {np.degrees(self.max_base_angles.max()):.2f} deg "
            f"(limit {np.degrees(self.universal_limit):.1f} deg)",
            f"spherical joint angle max: {np.degrees(self.max_platform_angles.max()):.2f} deg "
            f"(limit {np.degrees(self.spherical_limit):.1f} deg)",
            f"worst Jacobian condition number: {self.worst_condition:.3g} (limit {self.max_condition:.3g})",
            "result: " + ("reachable within every limit" if self.ok else f"{len(self.findings)} violation(s)"),
        ]
        lines += [f"  - {f}" for f in self.findings]
        return "\n".join(lines)


def check_range(platform, requirements: Requirements | None = None, *, poses: np.ndarray | None = None,
                max_condition: float = 50.0, **sampling) -> RangeCheck:
    """Check a platform against the demanded range.

    Args:
        platform: a :class:`~stewart_pin.model.StewartPlatform` (or anything with ``design`` and
            ``kinematics``).
        requirements: the demanded range; the design's own by default.
        poses: ``(M, 6)`` poses to check instead of sampling the range.
        max_condition: limit on the scaled IK-Jacobian condition number [-].
        **sampling: passed to :func:`sample_pose_range`.
    """
    design = platform.design
    req = design.requirements if requirements is None else requirements
    poses = sample_pose_range(req, **sampling) if poses is None else np.asarray(poses, dtype=float)
    ik = platform.kinematics.inverse_kinematics(poses)
    lengths = ik.leg_lengths
    base_angles = ik.base_joint_angles
    plat_angles = ik.platform_joint_angles
    cond = platform.kinematics.condition_numbers(poses)
    cyl, limits = design.cylinder, design.joint_limits
    findings: list[RangeFinding] = []

    def report(what, values, limit, unit, worst_is_max):
        for leg in range(6):
            col = values[:, leg]
            idx = int(np.argmax(col) if worst_is_max else np.argmin(col))
            bad = col[idx] > limit if worst_is_max else col[idx] < limit
            if bad:
                findings.append(RangeFinding(what, leg + 1, tuple(poses[idx]), float(col[idx]), limit, unit))

    report("leg length (shorter than the cylinder's closed length)", lengths, cyl.min_length, "m", False)
    report("leg length (longer than closed length + stroke)", lengths, cyl.max_length, "m", True)
    report("universal joint angle", base_angles, limits.universal, "rad", True)
    report("spherical joint angle", plat_angles, limits.spherical, "rad", True)
    worst = int(np.argmax(cond))
    if cond[worst] > max_condition:
        findings.append(RangeFinding("Jacobian condition number", 0, tuple(poses[worst]), float(cond[worst]),
                                     max_condition, "-"))
    return RangeCheck(
        poses=poses,
        min_lengths=lengths.min(axis=0),
        max_lengths=lengths.max(axis=0),
        strokes_needed=lengths.max(axis=0) - lengths.min(axis=0),
        max_base_angles=base_angles.max(axis=0),
        max_platform_angles=plat_angles.max(axis=0),
        worst_condition=float(cond[worst]),
        worst_condition_pose=poses[worst].copy(),
        cylinder_min_length=cyl.min_length,
        cylinder_max_length=cyl.max_length,
        cylinder_stroke=cyl.stroke,
        universal_limit=limits.universal,
        spherical_limit=limits.spherical,
        max_condition=max_condition,
        findings=findings,
    )
