"""Joint centres and stub ends from a design's geometry (SPEC §1).

Frames: the world frame has its origin ``O`` at the centre of the base joint centres ``B_i``
(which are coplanar for the paper's congruent legs) and ``z`` up. The platform frame moves with
the disc; at the neutral pose it sits at ``neutral_position`` with the world's orientation. For
the paper's hexagons its origin is the mass centre ``p`` of disc + payload.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stewart_pin.errors import GeometryError

__all__ = ["JointCentres", "hexagon_angles", "hexagon_joint_centres", "joint_centres"]


@dataclass(frozen=True, eq=False)
class JointCentres:
    """The joint geometry of a design, as arrays.

    Attributes:
        base: ``(6, 3)`` universal-joint centres ``B_i``, world frame [m].
        platform: ``(6, 3)`` spherical-joint centres ``T_i``, platform frame [m].
        neutral_position: ``(3,)`` platform-frame origin at the neutral pose, world frame [m].
        base_stub_ends: ``(6, 3)`` stub ends ``b_i`` on the base, world frame [m].
        platform_stub_ends: ``(6, 3)`` stub ends ``t_i`` on the disc, platform frame [m].
        base_stub_axes: ``(6, 3)`` unit vectors from ``b_i`` to ``B_i``, world frame.
        platform_stub_axes: ``(6, 3)`` unit vectors from ``t_i`` to ``T_i``, platform frame.
        body_origin: ``(3,)`` the origin the moving body's solids are given from, platform frame
            [m] (the disc centre ``q`` for the hexagons).
    """

    base: np.ndarray
    platform: np.ndarray
    neutral_position: np.ndarray
    base_stub_ends: np.ndarray
    platform_stub_ends: np.ndarray
    base_stub_axes: np.ndarray
    platform_stub_axes: np.ndarray
    body_origin: np.ndarray

    @property
    def neutral_legs(self) -> np.ndarray:
        """``(6, 3)`` leg vectors ``T_i - B_i`` at the neutral pose, world frame [m]."""
        return self.neutral_position + self.platform - self.base

    @property
    def neutral_lengths(self) -> np.ndarray:
        """``(6,)`` leg lengths at the neutral pose [m]."""
        return np.linalg.norm(self.neutral_legs, axis=1)


def hexagon_angles(half_angle: float, *, base: bool) -> np.ndarray:
    """Polar angles of the six stub ends [rad] (SPEC §1, paper Eq. 4a/4b).

    Disc: ``-theta_s, +theta_s`` then ``+120 deg`` per pair; base: ``theta_s - 60 deg,
    60 deg - theta_s`` then ``+120 deg`` per pair. Leg ``i`` joins base point ``i`` to disc point ``i``.
    """
    first = (half_angle - math.pi / 3, math.pi / 3 - half_angle) if base else (-half_angle, half_angle)
    return np.array([first[j % 2] + (j // 2) * 2 * math.pi / 3 for j in range(6)])


def hexagon_joint_centres(geometry, body) -> JointCentres:
    """Exact collinear construction of the joint centres (SPEC §1).

    ``B_i`` and ``T_i`` lie on the straight line ``b_i t_i`` at the stub lengths from its ends.
    The vertical distance ``H`` between the stub-end planes follows from the neutral height
    ``z_q0`` of the ``t_i`` plane above the ``B_i`` plane: ``z_q0 = H (1 - l_b / L)`` with
    ``L = sqrt(rho^2 + H^2)`` and ``rho`` the horizontal distance ``|b_i t_i|``; the left side is
    increasing in ``H``, so Newton's method from ``H = z_q0 + l_b`` converges.

    Args:
        geometry: a :class:`~stewart_pin.design.HexagonGeometry`.
        body: the :class:`~stewart_pin.design.MovingBody`, whose mass centre places the
            platform frame.

    Raises:
        GeometryError: when the legs are not longer than their two stubs.
    """
    g = geometry
    tb = hexagon_angles(g.base_half_angle, base=True)
    tt = hexagon_angles(g.platform_half_angle, base=False)
    b_h = g.base_radius * np.stack([np.cos(tb), np.sin(tb)], axis=1)
    t_h = g.platform_radius * np.stack([np.cos(tt), np.sin(tt)], axis=1)
    rho = float(np.linalg.norm(t_h[0] - b_h[0]))
    lb, lt, z0 = g.base_stub_length, g.platform_stub_length, g.neutral_height
    h = z0 + lb
    for _ in range(60):
        length = math.hypot(rho, h)
        f = h * (1.0 - lb / length) - z0
        df = 1.0 - lb * rho**2 / length**3
        step = f / df
        h -= step
        if abs(step) < 1e-15 * max(1.0, h):
            break
    length = math.hypot(rho, h)
    if not math.isfinite(length) or length <= lb + lt + 1e-9:
        raise GeometryError(
            f"the stubs ({lb:g} m + {lt:g} m) are as long as or longer than the stub-end distance "
            f"{length:g} m: no room for a cylinder (raise neutral_height or shorten the stubs)"
        )
    z_b = -lb * h / length
    b = np.column_stack([b_h, np.full(6, z_b)])
    t = np.column_stack([t_h, np.full(6, z_b + h)])
    axis = (t - b) / length
    base_centres = b + lb * axis
    top_centres = t - lt * axis
    _, com, _ = body.mass_properties()
    q0 = np.array([0.0, 0.0, z0])
    p0 = q0 + com
    # tidy round-off: the B_i plane is z = 0 by construction
    base_centres[:, 2] = 0.0
    return JointCentres(
        base=base_centres,
        platform=top_centres - p0,
        neutral_position=p0,
        base_stub_ends=b,
        platform_stub_ends=t - p0,
        base_stub_axes=axis.copy(),
        platform_stub_axes=-axis,
        body_origin=q0 - p0,
    )


def joint_centres(design) -> JointCentres:
    """The :class:`JointCentres` of any design (hexagon or explicit layout)."""
    from stewart_pin.design import HexagonGeometry

    g = design.geometry
    if isinstance(g, HexagonGeometry):
        return hexagon_joint_centres(g, design.moving_body)
    base = np.array(g.base_points, dtype=float)
    plat = np.array(g.platform_points, dtype=float)
    p0 = np.array(g.neutral_position, dtype=float)
    legs = p0 + plat - base
    axes = legs / np.linalg.norm(legs, axis=1)[:, None]
    base_axes = axes if g.base_stub_directions is None else np.array(g.base_stub_directions)
    plat_axes = -axes if g.platform_stub_directions is None else np.array(g.platform_stub_directions)
    return JointCentres(
        base=base,
        platform=plat,
        neutral_position=p0,
        base_stub_ends=base.copy(),
        platform_stub_ends=plat.copy(),
        base_stub_axes=base_axes,
        platform_stub_axes=plat_axes,
        body_origin=np.zeros(3),
    )
