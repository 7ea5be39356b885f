"""Motion profiles: the paper's basic motions, combined motions, sinusoids and sampled user data.

Conventions (SPEC §2), used by every function here:

- **Pose** ``(x, y, z, theta_x, theta_y, theta_z)`` [m, m, m, rad, rad, rad]: displacement of the
  platform frame from the neutral pose, world frame for the position; orientation
  ``R = Rx(theta_x) @ Ry(theta_y) @ Rz(theta_z)`` (roll, then pitch, then yaw about the moving
  axes; SciPy ``Rotation.from_euler("XYZ", ...)``).
- **Velocity** ``(v, omega)`` [m/s, rad/s]: ``v = d(x, y, z)/dt`` in the world frame; ``omega``
  the angular velocity in the platform (body) frame, ``[omega]x = R^T dR/dt``.
- **Acceleration** ``(a, alpha)`` [m/s^2, rad/s^2]: ``a = dv/dt`` in the world frame;
  ``alpha = d(omega)/dt``, the time derivative of the body-frame angular velocity (which is also
  the world-frame angular acceleration expressed in the body frame).

With ``R = Rx Ry Rz`` the body angular velocity is ``omega = E(theta) theta_dot`` with

.. code-block:: text

    E(theta) = [[ cos(ty) cos(tz),  sin(tz), 0],
                [-cos(ty) sin(tz),  cos(tz), 0],
                [ sin(ty),          0,       1]]

(columns: the roll axis ``Rz^T Ry^T e_x``, the pitch axis ``Rz^T e_y`` and the yaw axis ``e_z``,
all seen from the body), and ``alpha = E theta_ddot + dE/dt theta_dot``. ``E`` does not depend on
``theta_x``; it is singular only at ``theta_y = +-90 deg``. For a single rotation about one axis
``omega`` equals the Euler-angle rate, for several at once it does not.

Profiles:

- :func:`basic_motion`: the paper's basic motion of one DOF (SPEC §6): from rest at neutral,
  accelerate at the demanded acceleration to the top rate, cruise, decelerate to rest at the
  extreme of the demanded range, optionally dwell, and come back to neutral the same way. When the
  range is too short to reach the top rate the profile is triangular.
- :func:`combined_motion`: several DOFs at once; by default phase-synchronised (one common
  timing, a straight line in pose coordinates, the fastest such profile within every DOF's
  limits).
- :func:`sinusoid`: ``amplitude * sin(2 pi f t + phase)`` per DOF, with optional smooth ramps.
- :func:`from_samples`: user poses, differentiated by a cubic spline or finite differences.

All generated trajectories sample a uniform grid that contains ``t = 0`` and the end time
exactly; its spacing is the largest ``duration / n`` not above ``1 / sample_rate`` (``n`` even
for the out-and-back profiles, so their turnaround instant is a sample), so the realised
:attr:`Trajectory.sample_rate` is at or slightly above the one requested.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stewart_pin.design import DOF_NAMES, Design, Requirements
from stewart_pin.errors import InputError, ShapeError
from stewart_pin.kinematics import rotation_matrices

__all__ = [
    "DEFAULT_MOTIONS",
    "MAX_SAMPLES",
    "Trajectory",
    "rotation_matrix",
    "euler_rate_matrix",
    "euler_rates_to_body",
    "euler_accelerations_to_body",
    "body_to_euler_rates",
    "body_to_euler_accelerations",
    "basic_motion",
    "combined_motion",
    "paper_motions",
    "demanded_motions",
    "NAMED_MOTIONS",
    "named_motion",
    "motion_names",
    "sinusoid",
    "from_samples",
]

DEFAULT_MOTIONS: tuple[str, ...] = DOF_NAMES
"""The paper's six basic motions, one per DOF, in :data:`~stewart_pin.design.DOF_NAMES` order."""

MAX_SAMPLES = 50_000_000
"""Largest number of samples a generated trajectory may have (guards against a typo in a rate)."""

_UNITS = ("m", "m", "m", "rad", "rad", "rad")
_RATE_UNITS = ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
_HALF_PI = 0.5 * math.pi

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------


def _scalar(name: str, value: Any, unit: str, *, positive: bool = False, non_negative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be a real number [{unit}], got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name} must be finite [{unit}], got {v!r}")
    if positive and v <= 0.0:
        raise InputError(f"{name} = {v:g} {unit} must be positive (allowed range (0, inf) {unit})")
    if non_negative and v < 0.0:
        raise InputError(f"{name} = {v:g} {unit} must not be negative (allowed range [0, inf) {unit})")
    return v


def _as_float_array(name: str, value: Any, unit: str) -> FloatArray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array [{unit}]: {exc}") from None
    return a


def _check_finite(name: str, a: FloatArray, unit: str) -> None:
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        idx = tuple(int(i) for i in bad)
        raise InputError(f"{name} must be finite [{unit}]; entry {idx} is {a[idx]!r}")


def _array(name: str, value: Any, shape: tuple[int | None, ...], unit: str) -> FloatArray:
    """A finite float array of the given shape (``None`` = any length along that axis)."""
    a = _as_float_array(name, value, unit)
    if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape, strict=True)):
        expected = (
            "("
            + ", ".join("N" if s is None else str(s) for s in shape)
            + ("," if len(shape) == 1 else "")
            + ")"
        )
        raise ShapeError(f"{name} must have shape {expected} [{unit}], got shape {a.shape}")
    _check_finite(name, a, unit)
    return a


def _per_dof(name: str, value: Any, unit: str) -> FloatArray:
    """A scalar broadcast to the six DOFs, or a ``(6,)`` array."""
    a = _as_float_array(name, value, unit)
    if a.shape == ():
        a = np.full(6, float(a))
    elif a.shape != (6,):
        raise ShapeError(f"{name} must be a scalar or have shape (6,) [{unit}], got shape {a.shape}")
    _check_finite(name, a, unit)
    return a


def _vec3(name: str, value: Any, unit: str) -> FloatArray:
    a = _as_float_array(name, value, unit)
    if a.ndim == 0 or a.shape[-1] != 3:
        raise ShapeError(f"{name} must have shape (..., 3) [{unit}], got shape {a.shape}")
    _check_finite(name, a, unit)
    return a


def _broadcast(*named: tuple[str, FloatArray]) -> tuple[FloatArray, ...]:
    try:
        shape = np.broadcast_shapes(*(a.shape for _, a in named))
    except ValueError:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in named)
        raise ShapeError(f"shapes do not broadcast: {shapes} (each must be (..., 3))") from None
    return tuple(np.broadcast_to(a, shape) for _, a in named)


def _requirements(requirements: Any) -> Requirements:
    if isinstance(requirements, Design):
        return requirements.requirements
    if not isinstance(requirements, Requirements):
        raise InputError(
            f"requirements must be a Requirements or a Design, got {type(requirements).__name__}"
        )
    return requirements


def _dof_index(dof: Any) -> int:
    if isinstance(dof, str):
        key = dof.strip().lower()
        if key not in DOF_NAMES:
            raise InputError(f"dof {dof!r} is not one of {', '.join(DOF_NAMES)} (or an index 0-5)")
        return DOF_NAMES.index(key)
    if isinstance(dof, (int, np.integer)) and not isinstance(dof, bool):
        if not 0 <= int(dof) <= 5:
            raise InputError(
                f"dof index {int(dof)} is outside the allowed range 0-5 ({', '.join(DOF_NAMES)})"
            )
        return int(dof)
    raise InputError(f"dof must be a name ({', '.join(DOF_NAMES)}) or an index 0-5, got {dof!r}")


def _direction(value: Any) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or value not in (1, -1)
    ):
        raise InputError(f"direction must be +1 (towards pose_max) or -1 (towards pose_min), got {value!r}")
    return int(value)


def _grid(duration: float, sample_rate: float, *, even: bool = False) -> FloatArray:
    """Uniform grid on ``[0, duration]`` with spacing ``<= 1/sample_rate`` (``even``: even count of steps)."""
    n_float = duration * sample_rate
    if n_float + 1 > MAX_SAMPLES:
        raise InputError(
            f"{duration:g} s at {sample_rate:g} Hz needs {n_float + 1:.3g} samples, more than the allowed "
            f"{MAX_SAMPLES:g}; lower sample_rate or duration"
        )
    n = max(1, math.ceil(n_float - 1e-9))
    if even and n % 2:
        n += 1
    return np.linspace(0.0, duration, n + 1)


# --------------------------------------------------------------------------------------------
# rotations and the Euler-rate map
# --------------------------------------------------------------------------------------------


def rotation_matrix(theta: ArrayLike) -> FloatArray:
    """Orientation ``R = Rx(theta_x) @ Ry(theta_y) @ Rz(theta_z)`` (SPEC §2).

    Args:
        theta: ``(..., 3)`` Euler angles ``(theta_x, theta_y, theta_z)`` [rad].

    Returns:
        ``(..., 3, 3)`` rotation matrices; ``R @ p_body`` gives a platform-frame vector in the
        world frame.

    Raises:
        ShapeError: ``theta`` does not end in 3. InputError: non-finite angles.
    """
    return rotation_matrices(_vec3("theta", theta, "rad"))


def euler_rate_matrix(theta: ArrayLike) -> FloatArray:
    """The matrix ``E(theta)`` with ``omega_body = E(theta) @ theta_dot`` (see the module docstring).

    Args:
        theta: ``(..., 3)`` Euler angles ``(theta_x, theta_y, theta_z)`` [rad].

    Returns:
        ``(..., 3, 3)`` matrices [-]; ``det E = cos(theta_y)``.
    """
    t = _vec3("theta", theta, "rad")
    cy, cz = np.cos(t[..., 1]), np.cos(t[..., 2])
    sy, sz = np.sin(t[..., 1]), np.sin(t[..., 2])
    e = np.zeros(t.shape[:-1] + (3, 3))
    e[..., 0, 0] = cy * cz
    e[..., 0, 1] = sz
    e[..., 1, 0] = -cy * sz
    e[..., 1, 1] = cz
    e[..., 2, 0] = sy
    e[..., 2, 2] = 1.0
    return e


def _euler_rate_matrix_dot(t: FloatArray, td: FloatArray) -> FloatArray:
    """``dE/dt`` for angles ``t`` and angle rates ``td`` (both ``(..., 3)``, already validated)."""
    cy, cz = np.cos(t[..., 1]), np.cos(t[..., 2])
    sy, sz = np.sin(t[..., 1]), np.sin(t[..., 2])
    dy, dz = td[..., 1], td[..., 2]
    ed = np.zeros(t.shape[:-1] + (3, 3))
    ed[..., 0, 0] = -sy * cz * dy - cy * sz * dz
    ed[..., 0, 1] = cz * dz
    ed[..., 1, 0] = sy * sz * dy - cy * cz * dz
    ed[..., 1, 1] = -sz * dz
    ed[..., 2, 0] = cy * dy
    return ed


def euler_rates_to_body(theta: ArrayLike, theta_dot: ArrayLike) -> FloatArray:
    """Body-frame angular velocity from Euler angles and their rates.

    Args:
        theta: ``(..., 3)`` Euler angles ``(theta_x, theta_y, theta_z)`` of ``R = Rx Ry Rz`` [rad].
        theta_dot: ``(..., 3)`` their time derivatives [rad/s] (broadcast against ``theta``).

    Returns:
        ``(..., 3)`` angular velocity ``omega`` in the platform (body) frame,
        ``[omega]x = R^T dR/dt`` [rad/s].
    """
    t, td = _broadcast(
        ("theta", _vec3("theta", theta, "rad")), ("theta_dot", _vec3("theta_dot", theta_dot, "rad/s"))
    )
    return np.einsum("...ij,...j->...i", euler_rate_matrix(t), td)


def euler_accelerations_to_body(theta: ArrayLike, theta_dot: ArrayLike, theta_ddot: ArrayLike) -> FloatArray:
    """Body-frame angular acceleration ``alpha = d(omega)/dt = E theta_ddot + dE/dt theta_dot``.

    Args:
        theta: ``(..., 3)`` Euler angles [rad].
        theta_dot: ``(..., 3)`` Euler-angle rates [rad/s].
        theta_ddot: ``(..., 3)`` Euler-angle accelerations [rad/s^2].

    Returns:
        ``(..., 3)`` angular acceleration in the platform (body) frame [rad/s^2].
    """
    t, td, tdd = _broadcast(
        ("theta", _vec3("theta", theta, "rad")),
        ("theta_dot", _vec3("theta_dot", theta_dot, "rad/s")),
        ("theta_ddot", _vec3("theta_ddot", theta_ddot, "rad/s^2")),
    )
    return np.einsum("...ij,...j->...i", euler_rate_matrix(t), tdd) + np.einsum(
        "...ij,...j->...i", _euler_rate_matrix_dot(t, td), td
    )


def _check_not_gimbal_locked(t: FloatArray) -> FloatArray:
    cy = np.cos(t[..., 1])
    if np.any(np.abs(cy) < 1e-9):
        bad = float(t[..., 1][np.abs(cy) < 1e-9].ravel()[0])
        raise InputError(
            f"theta_y = {math.degrees(bad):g} deg is at the +-90 deg singularity of the XYZ Euler angles; "
            f"Euler rates are undefined there (allowed range (-90, 90) deg)"
        )
    return cy


def body_to_euler_rates(theta: ArrayLike, omega: ArrayLike) -> FloatArray:
    """Euler-angle rates from the body-frame angular velocity, ``theta_dot = E(theta)^-1 omega``.

    Args:
        theta: ``(..., 3)`` Euler angles [rad]; ``theta_y`` must not be +-90 deg.
        omega: ``(..., 3)`` angular velocity in the platform (body) frame [rad/s].

    Returns:
        ``(..., 3)`` Euler-angle rates [rad/s].

    Raises:
        InputError: ``theta_y`` at +-90 deg (gimbal lock), or non-finite input.
    """
    t, w = _broadcast(("theta", _vec3("theta", theta, "rad")), ("omega", _vec3("omega", omega, "rad/s")))
    cy = _check_not_gimbal_locked(t)
    sy = np.sin(t[..., 1])
    cz, sz = np.cos(t[..., 2]), np.sin(t[..., 2])
    # E^-1 written out: rows (cz/cy, -sz/cy, 0), (sz, cz, 0), (-sy cz/cy, sy sz/cy, 1)
    a = (cz * w[..., 0] - sz * w[..., 1]) / cy
    out = np.empty(t.shape)
    out[..., 0] = a
    out[..., 1] = sz * w[..., 0] + cz * w[..., 1]
    out[..., 2] = w[..., 2] - sy * a
    return out


def body_to_euler_accelerations(theta: ArrayLike, omega: ArrayLike, alpha: ArrayLike) -> FloatArray:
    """Euler-angle accelerations ``theta_ddot = E^-1 (alpha - dE/dt theta_dot)``.

    Args:
        theta: ``(..., 3)`` Euler angles [rad]; ``theta_y`` must not be +-90 deg.
        omega: ``(..., 3)`` body-frame angular velocity [rad/s].
        alpha: ``(..., 3)`` body-frame angular acceleration ``d(omega)/dt`` [rad/s^2].

    Returns:
        ``(..., 3)`` Euler-angle accelerations [rad/s^2].
    """
    t, w, al = _broadcast(
        ("theta", _vec3("theta", theta, "rad")),
        ("omega", _vec3("omega", omega, "rad/s")),
        ("alpha", _vec3("alpha", alpha, "rad/s^2")),
    )
    td = body_to_euler_rates(t, w)
    rhs = al - np.einsum("...ij,...j->...i", _euler_rate_matrix_dot(t, td), td)
    return body_to_euler_rates(t, rhs)


def _pose_derivatives(
    poses: FloatArray, pose_dot: FloatArray, pose_ddot: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """SPEC velocities and accelerations from the time derivatives of the pose coordinates."""
    vel = pose_dot.copy()
    acc = pose_ddot.copy()
    t, td, tdd = poses[:, 3:], pose_dot[:, 3:], pose_ddot[:, 3:]
    e = euler_rate_matrix(t)
    vel[:, 3:] = np.einsum("nij,nj->ni", e, td)
    acc[:, 3:] = np.einsum("nij,nj->ni", e, tdd) + np.einsum("nij,nj->ni", _euler_rate_matrix_dot(t, td), td)
    return vel, acc


# --------------------------------------------------------------------------------------------
# the result
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled platform motion in the SPEC §2 conventions.

    Attributes:
        time: ``(N,)`` sample instants, strictly increasing [s] (``N >= 2``).
        poses: ``(N, 6)`` poses ``(x, y, z, theta_x, theta_y, theta_z)`` from neutral; position in
            the world frame [m], XYZ Euler angles of ``R = Rx Ry Rz`` [rad].
        velocities: ``(N, 6)`` ``(v, omega)``: linear velocity in the world frame [m/s], angular
            velocity in the platform (body) frame [rad/s].
        accelerations: ``(N, 6)`` ``(a, alpha)``: linear acceleration in the world frame [m/s^2],
            ``alpha = d(omega)/dt`` of the body-frame angular velocity [rad/s^2].
        name: a label for reports and plots.
        switch_times: instants where the acceleration jumps (phase changes of a piecewise
            constant-acceleration profile), including the start and end of motion [s]; empty for
            smooth trajectories. At a switch instant the samples hold the value of the phase that
            starts there (right-continuous), and zero after the motion ends.

    The arrays are read-only copies. ``len(traj)`` is ``N``; ``traj[i:j]`` (a slice of samples,
    positive step, at least two samples) is a new :class:`Trajectory`.
    """

    time: FloatArray
    poses: FloatArray
    velocities: FloatArray
    accelerations: FloatArray
    name: str = "trajectory"
    switch_times: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        time = np.array(_array("time", self.time, (None,), "s"), dtype=float)
        n = time.shape[0]
        if n < 2:
            raise ShapeError(f"a trajectory needs at least 2 samples, got time of shape {time.shape}")
        steps = np.diff(time)
        if np.any(steps <= 0.0):
            k = int(np.argmax(steps <= 0.0))
            raise InputError(
                f"time must be strictly increasing [s]; sample {k + 1} ({time[k + 1]:g} s) does not follow "
                f"sample {k} ({time[k]:g} s)"
            )
        object.__setattr__(self, "time", time)
        for field_name, unit in (
            ("poses", "m, rad"),
            ("velocities", "m/s, rad/s"),
            ("accelerations", "m/s^2, rad/s^2"),
        ):
            a = np.array(_array(field_name, getattr(self, field_name), (n, 6), unit), dtype=float)
            object.__setattr__(self, field_name, a)
        object.__setattr__(self, "name", str(self.name))
        sw = tuple(_scalar("switch_times entry", s, "s") for s in self.switch_times)
        object.__setattr__(self, "switch_times", tuple(sorted(sw)))
        for field_name in ("time", "poses", "velocities", "accelerations"):
            getattr(self, field_name).setflags(write=False)

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def __getitem__(self, index: slice) -> Trajectory:
        if not isinstance(index, slice):
            raise TypeError(f"index a Trajectory by a slice of samples (e.g. traj[100:200]), got {index!r}")
        step = 1 if index.step is None else index.step
        if step <= 0:
            raise InputError(f"a Trajectory slice needs a positive step, got {step}")
        time = self.time[index]
        if time.shape[0] < 2:
            raise InputError(
                f"slice {index} of a {len(self)}-sample trajectory leaves {time.shape[0]} samples (need 2)"
            )
        t0, t1 = float(time[0]), float(time[-1])
        return Trajectory(
            time,
            self.poses[index],
            self.velocities[index],
            self.accelerations[index],
            name=self.name,
            switch_times=tuple(s for s in self.switch_times if t0 <= s <= t1),
        )

    def __repr__(self) -> str:
        return (
            f"Trajectory(name={self.name!r}, samples={len(self)}, "
            f"time=[{self.time[0]:g}, {self.time[-1]:g}] s, sample_rate={self.sample_rate:g} Hz)"
        )

    @property
    def duration(self) -> float:
        """``time[-1] - time[0]`` [s]."""
        return float(self.time[-1] - self.time[0])

    @property
    def sample_rate(self) -> float:
        """Mean sample rate ``(N - 1) / duration`` [Hz] (the exact rate for a uniform grid)."""
        return (len(self) - 1) / self.duration

    @property
    def is_uniform(self) -> bool:
        """Whether the samples are equally spaced (to 1e-9 of the mean step)."""
        steps = np.diff(self.time)
        return bool(np.all(np.abs(steps - steps.mean()) <= 1e-9 * steps.mean()))

    def rotation_matrices(self) -> FloatArray:
        """``(N, 3, 3)`` platform orientations ``R = Rx Ry Rz`` (platform frame to world frame)."""
        return rotation_matrix(self.poses[:, 3:])

    def euler_rates(self) -> FloatArray:
        """``(N, 3)`` Euler-angle rates ``d(theta)/dt`` [rad/s] (from ``omega`` by ``E^-1``)."""
        return body_to_euler_rates(self.poses[:, 3:], self.velocities[:, 3:])


# --------------------------------------------------------------------------------------------
# piecewise constant-acceleration profiles
# --------------------------------------------------------------------------------------------


def _leg(tau: FloatArray, t_leg: float, t_acc: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Normalised rest-to-rest move from 0 to 1 in ``t_leg`` with accel/decel phases of ``t_acc``.

    Peak rate ``1 / (t_leg - t_acc)`` [1/s], acceleration ``+-1 / (t_acc (t_leg - t_acc))`` [1/s^2];
    ``s = 0`` before the move, ``1`` after. Right-continuous at the phase changes.
    """
    u = t_leg - t_acc
    rate = 1.0 / u
    acc = rate / t_acc
    r = t_leg - tau
    phase1 = (tau >= 0.0) & (tau < t_acc)
    phase2 = (tau >= t_acc) & (tau < t_leg - t_acc)
    phase3 = (tau >= max(t_leg - t_acc, t_acc)) & (tau < t_leg)
    after = tau >= t_leg
    s = np.select(
        [phase1, phase2, phase3, after],
        [0.5 * acc * tau**2, rate * (tau - 0.5 * t_acc), 1.0 - 0.5 * acc * r**2, 1.0],
    )
    sd = np.select([phase1, phase2, phase3], [acc * tau, rate, acc * r], 0.0)
    sdd = np.select([phase1, phase2, phase3], [acc, 0.0, -acc], 0.0)
    return s, sd, sdd


def _leg_timing(dist: FloatArray, vmax: FloatArray, amax: FloatArray) -> tuple[float, float]:
    """Shortest common timing ``(t_leg, t_acc)`` moving every DOF its distance within its limits.

    With every DOF on the same normalised profile, DOF ``j`` peaks at ``d_j / u`` (``u = t_leg -
    t_acc``) and accelerates at ``d_j / (t_acc u)``. The limits ask ``u >= d_j / v_j`` and
    ``t_acc u >= d_j / a_j``; ``t_leg = u + t_acc`` is shortest for ``u = max(max_j d_j / v_j,
    sqrt(S))``, ``t_acc = S / u`` with ``S = max_j d_j / a_j``. For one DOF this is the familiar
    trapezoid (``t_leg = d/v + v/a``) or, when ``d < v^2/a``, the triangle (``t_leg = 2 sqrt(d/a)``).
    """
    moving = dist > 0.0
    u0 = float(np.max(dist[moving] / vmax[moving]))
    s = float(np.max(dist[moving] / amax[moving]))
    u = max(u0, math.sqrt(s))
    return u + s / u, s / u


def _switch_times(t_leg: float, t_acc: float, dwell: float) -> list[float]:
    t_ret = t_leg + dwell
    out = [0.0, t_acc, t_leg - t_acc, t_ret + t_acc, t_ret + t_leg - t_acc, t_ret + t_leg]
    if dwell > 0.0:
        out += [t_leg, t_ret]
    return out


def _dedupe(times: Iterable[float]) -> tuple[float, ...]:
    out: list[float] = []
    for t in sorted(times):
        if not out or t - out[-1] > 1e-12 * max(1.0, abs(t)):
            out.append(float(t))
    return tuple(out)


def _demand(req: Requirements, index: int, direction: int) -> tuple[float, float, float]:
    """Distance to the extreme, top rate and acceleration of one DOF; raises if it cannot move."""
    name, unit, rate_unit = DOF_NAMES[index], _UNITS[index], _RATE_UNITS[index]
    extreme = req.pose_max[index] if direction > 0 else req.pose_min[index]
    which = "pose_max" if direction > 0 else "pose_min"
    d = abs(float(extreme))
    v, a = float(req.velocity_max[index]), float(req.acceleration[index])
    if d == 0.0:
        raise InputError(
            f"{name} cannot move in direction {direction:+d}: {which} = {extreme:g} {unit} "
            f"(the range must extend beyond neutral on that side)"
        )
    if v <= 0.0 or a <= 0.0:
        raise InputError(
            f"{name} cannot move: velocity_max = {v:g} {rate_unit} and acceleration = {a:g} {rate_unit}^2 "
            f"must be positive"
        )
    return d, v, a


def _motion_name(indices: Sequence[int], directions: Sequence[int]) -> str:
    return " & ".join(
        f"{DOF_NAMES[i]} {'+' if s > 0 else '-'}" for i, s in zip(indices, directions, strict=True)
    )


def _profile(
    req: Requirements,
    indices: list[int],
    directions: list[int],
    *,
    dwell: float,
    synchronise: bool,
    sample_rate: float,
    name: str | None,
) -> Trajectory:
    demands = [_demand(req, i, s) for i, s in zip(indices, directions, strict=True)]
    dist = np.array([d for d, _, _ in demands])
    vmax = np.array([v for _, v, _ in demands])
    amax = np.array([a for _, _, a in demands])
    signed = dist * np.array(directions, dtype=float)

    if synchronise:
        timings = [_leg_timing(dist, vmax, amax)] * len(indices)
    else:
        timings = [
            _leg_timing(dist[k : k + 1], vmax[k : k + 1], amax[k : k + 1]) for k in range(len(indices))
        ]
    total = max(2.0 * t_leg + dwell for t_leg, _ in timings)
    # an even number of steps puts the turnaround of a synchronised move without dwell on a sample
    time = _grid(total, sample_rate, even=True)

    q = np.zeros((time.shape[0], 6))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    switches: list[float] = []
    cache: dict[tuple[float, float], tuple[FloatArray, FloatArray, FloatArray]] = {}
    for k, (index, (t_leg, t_acc)) in enumerate(zip(indices, timings, strict=True)):
        if (t_leg, t_acc) not in cache:
            s1, sd1, sdd1 = _leg(time, t_leg, t_acc)
            s2, sd2, sdd2 = _leg(time - (t_leg + dwell), t_leg, t_acc)
            cache[(t_leg, t_acc)] = (s1 - s2, sd1 - sd2, sdd1 - sdd2)
        s, sd, sdd = cache[(t_leg, t_acc)]
        q[:, index] = signed[k] * s
        qd[:, index] = signed[k] * sd
        qdd[:, index] = signed[k] * sdd
        switches += _switch_times(t_leg, t_acc, dwell)

    vel, acc = _pose_derivatives(q, qd, qdd)
    return Trajectory(
        time, q, vel, acc, name=name or _motion_name(indices, directions), switch_times=_dedupe(switches)
    )


def basic_motion(
    requirements: Requirements | Design,
    dof: str | int,
    *,
    sample_rate: float = 1000.0,
    direction: int = +1,
    dwell: float = 0.0,
    name: str | None = None,
) -> Trajectory:
    """The paper's basic motion of one DOF (SPEC §6), out to the extreme of its range and back.

    From rest at neutral the DOF accelerates at ``acceleration[dof]`` to ``velocity_max[dof]``,
    cruises, decelerates at the same rate to rest exactly at the extreme (``pose_max[dof]`` for
    ``direction=+1``, ``pose_min[dof]`` for ``-1``), holds there for ``dwell`` and returns to
    neutral the same way. If the distance ``d`` is shorter than ``v^2/a`` the top rate is not
    reached and each leg is triangular with peak rate ``sqrt(a d)``. Per leg the duration is
    ``d/v + v/a`` (trapezoid) or ``2 sqrt(d/a)`` (triangle); the whole motion takes twice that plus
    ``dwell``. The other five DOFs stay at zero. The acceleration is piecewise constant; see
    :attr:`Trajectory.switch_times`.

    For a single rotation the Euler-angle rate equals the body angular velocity, so the rotational
    limits apply to ``omega`` directly.

    Args:
        requirements: the demanded range and rates (a :class:`~stewart_pin.design.Requirements`,
            or a :class:`~stewart_pin.design.Design` whose requirements are used).
        dof: a name from ``DOF_NAMES`` (``"surge"`` ... ``"yaw"``) or an index 0-5.
        sample_rate: requested sample rate [Hz]; the grid contains ``t = 0`` and the end time, with
            an even number of equal steps no longer than ``1 / sample_rate`` (so without dwell the
            turnaround instant is a sample).
        direction: ``+1`` towards ``pose_max``, ``-1`` towards ``pose_min``.
        dwell: rest at the extreme [s], ``>= 0``.
        name: label; default ``"<dof> +"`` or ``"<dof> -"``.

    Returns:
        The :class:`Trajectory` (poses [m, rad]; linear rates in the world frame, angular rates in
        the platform frame).

    Raises:
        InputError: unknown DOF, bad direction, non-positive or non-finite ``sample_rate``,
            negative ``dwell``, or a DOF that cannot move (zero range on that side, zero rate).
    """
    req = _requirements(requirements)
    index = _dof_index(dof)
    fs = _scalar("sample_rate", sample_rate, "Hz", positive=True)
    hold = _scalar("dwell", dwell, "s", non_negative=True)
    return _profile(
        req, [index], [_direction(direction)], dwell=hold, synchronise=True, sample_rate=fs, name=name
    )


def combined_motion(
    requirements: Requirements | Design,
    dofs: Sequence[str | int] | str | int,
    *,
    sample_rate: float = 1000.0,
    direction: int | Sequence[int] = +1,
    dwell: float = 0.0,
    synchronise: bool = True,
    name: str | None = None,
) -> Trajectory:
    """Several basic motions at once, out to the extremes of their ranges and back to neutral.

    Each DOF in ``dofs`` moves from neutral to its extreme (``pose_max`` or ``pose_min`` by its
    ``direction``) and back, in its own pose coordinate (for rotations: its XYZ Euler angle).

    - ``synchronise=True`` (default): all DOFs share one timing — they start, switch phase, reach
      their extremes and stop together, so the path is a straight line in pose coordinates. The
      timing is the shortest that keeps every DOF within its ``velocity_max`` and ``acceleration``
      (at least one DOF reaches one of its limits): with ``S = max d_j / a_j`` and
      ``u = max(max d_j / v_j, sqrt(S))``, each leg lasts ``u + S/u`` with accel/decel phases of
      ``S/u``; DOF ``j`` peaks at ``d_j / u``.
    - ``synchronise=False``: each DOF runs its own time-optimal :func:`basic_motion` from ``t = 0``
      and rests at neutral once done, until the slowest one finishes.

    The limits of the rotational DOFs bound the Euler-angle rates; the body angular velocity
    ``omega = E(theta) theta_dot`` (reported in the result) differs from them at second order in
    the angles, and ``alpha`` includes ``dE/dt theta_dot``.

    Args:
        requirements: a :class:`~stewart_pin.design.Requirements` or a
            :class:`~stewart_pin.design.Design`.
        dofs: DOF names or indices 0-5, each at most once (a single name or index is accepted).
        sample_rate: requested sample rate [Hz] (see :func:`basic_motion` for the grid).
        direction: ``+1`` / ``-1`` for all DOFs, or one per entry of ``dofs``.
        dwell: rest at the extremes [s], ``>= 0``.
        synchronise: common timing (default) or independent time-optimal profiles.
        name: label; default lists the DOFs and directions, e.g. ``"surge + & roll -"``.

    Returns:
        The :class:`Trajectory` in the SPEC §2 conventions.

    Raises:
        InputError: empty or repeated ``dofs``, unknown DOF, bad directions, bad ``sample_rate`` or
            ``dwell``, or a DOF that cannot move. ShapeError: ``direction`` length differs from ``dofs``.
    """
    req = _requirements(requirements)
    if isinstance(dofs, (str, int, np.integer)):
        dofs = [dofs]
    indices = [_dof_index(d) for d in dofs]
    if not indices:
        raise InputError("dofs must name at least one DOF")
    if len(set(indices)) != len(indices):
        repeated = sorted({DOF_NAMES[i] for i in indices if indices.count(i) > 1})
        raise InputError(f"dofs must not repeat a DOF; repeated: {', '.join(repeated)}")
    if not isinstance(direction, str) and np.ndim(direction) > 0:
        signs = list(np.ravel(np.asarray(direction, dtype=object)))
        if np.ndim(direction) != 1 or len(signs) != len(indices):
            raise ShapeError(
                f"direction has shape {np.shape(direction)}, expected one entry per DOF ({len(indices)},) "
                f"or a scalar"
            )
        directions = [_direction(s.item() if isinstance(s, np.generic) else s) for s in signs]
    else:
        directions = [_direction(direction)] * len(indices)
    fs = _scalar("sample_rate", sample_rate, "Hz", positive=True)
    hold = _scalar("dwell", dwell, "s", non_negative=True)
    return _profile(
        req, indices, directions, dwell=hold, synchronise=bool(synchronise), sample_rate=fs, name=name
    )


def paper_motions(
    requirements: Requirements | Design,
    *,
    sample_rate: float = 1000.0,
    direction: int = +1,
    dwell: float = 0.0,
) -> dict[str, Trajectory]:
    """The paper's six basic motions (surge, sway, heave, roll, pitch, yaw), one :func:`basic_motion` each.

    Args:
        requirements: a :class:`~stewart_pin.design.Requirements` or a
            :class:`~stewart_pin.design.Design`.
        sample_rate: requested sample rate [Hz].
        direction: ``+1`` towards ``pose_max``, ``-1`` towards ``pose_min``.
        dwell: rest at the extreme [s].

    Returns:
        ``{dof_name: Trajectory}`` in :data:`DEFAULT_MOTIONS` order. A DOF that is not demanded to
        move (zero range on that side, or zero rate) is left out.
    """
    req = _requirements(requirements)
    sign = _direction(direction)
    out: dict[str, Trajectory] = {}
    for index, dof in enumerate(DEFAULT_MOTIONS):
        extreme = req.pose_max[index] if sign > 0 else req.pose_min[index]
        if extreme == 0.0 or req.velocity_max[index] <= 0.0 or req.acceleration[index] <= 0.0:
            continue
        out[dof] = basic_motion(req, index, sample_rate=sample_rate, direction=sign, dwell=dwell, name=dof)
    return out


# --------------------------------------------------------------------------------------------
# sinusoids
# --------------------------------------------------------------------------------------------


def _smoothstep(tau: FloatArray, length: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Quintic ramp 0 -> 1 over ``length`` with zero first and second derivatives at both ends."""
    x = np.clip(tau / length, 0.0, 1.0)
    w = x**3 * (10.0 - 15.0 * x + 6.0 * x**2)
    wd = 30.0 * x**2 * (1.0 - x) ** 2 / length
    wdd = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / length**2
    return w, wd, wdd


def sinusoid(
    amplitude: ArrayLike,
    frequency: ArrayLike,
    duration: float,
    *,
    phase: ArrayLike = 0.0,
    sample_rate: float = 1000.0,
    ramp: float = 0.0,
    ramp_out: float = 0.0,
    name: str = "sinusoid",
) -> Trajectory:
    """Sinusoidal motion of every DOF about neutral: ``q_j(t) = w(t) A_j sin(2 pi f_j t + phi_j)``.

    ``q`` are the pose coordinates (world-frame position [m], XYZ Euler angles [rad]). Without ramps
    ``w = 1``, so the linear rates are ``A 2 pi f cos(...)`` and ``-A (2 pi f)^2 sin(...)``; the
    angular velocity and acceleration are mapped to the platform frame through ``E(theta)``
    (equal to the Euler-angle rates when only one angle moves).

    ``ramp`` / ``ramp_out`` > 0 multiply by a quintic window ``w(t)`` rising from 0 to 1 over the
    first ``ramp`` seconds and falling back over the last ``ramp_out`` seconds (zero slope and
    curvature at its ends), so the motion starts (ends) at rest at neutral with zero acceleration,
    and velocities and accelerations stay continuous.

    Args:
        amplitude: ``(6,)`` amplitudes ``A_j`` [m, m, m, rad, rad, rad]; rotations within +-90 deg.
        frequency: scalar or ``(6,)`` frequencies ``f_j`` [Hz], positive and below half the sample
            rate.
        duration: length of the motion [s], positive.
        phase: scalar or ``(6,)`` phases ``phi_j`` [rad].
        sample_rate: requested sample rate [Hz]; the grid contains 0 and ``duration``.
        ramp: ramp-in time [s], ``>= 0``.
        ramp_out: ramp-out time [s], ``>= 0``; ``ramp + ramp_out <= duration``.
        name: label.

    Returns:
        The :class:`Trajectory` (``switch_times`` empty: the motion is smooth).

    Raises:
        ShapeError: ``amplitude``, ``frequency`` or ``phase`` of the wrong shape. InputError:
            non-finite values, non-positive ``frequency``/``duration``/``sample_rate``, a frequency
            at or above half the sample rate, a rotation amplitude of 90 deg or more, bad ramps.
    """
    amp = _array("amplitude", amplitude, (6,), "m, m, m, rad, rad, rad")
    freq = _per_dof("frequency", frequency, "Hz")
    phi = _per_dof("phase", phase, "rad")
    length = _scalar("duration", duration, "s", positive=True)
    fs = _scalar("sample_rate", sample_rate, "Hz", positive=True)
    t_in = _scalar("ramp", ramp, "s", non_negative=True)
    t_out = _scalar("ramp_out", ramp_out, "s", non_negative=True)
    if np.any(freq <= 0.0):
        j = int(np.argmax(freq <= 0.0))
        raise InputError(
            f"frequency of {DOF_NAMES[j]} = {freq[j]:g} Hz must be positive (allowed range (0, inf) Hz)"
        )
    if np.any(freq >= 0.5 * fs):
        j = int(np.argmax(freq >= 0.5 * fs))
        raise InputError(
            f"frequency of {DOF_NAMES[j]} = {freq[j]:g} Hz must be below half the sample rate "
            f"({0.5 * fs:g} Hz at sample_rate {fs:g} Hz)"
        )
    if np.any(np.abs(amp[3:]) >= _HALF_PI):
        j = 3 + int(np.argmax(np.abs(amp[3:]) >= _HALF_PI))
        raise InputError(
            f"{DOF_NAMES[j]} amplitude {amp[j]:g} rad ({math.degrees(amp[j]):g} deg) must stay inside "
            f"(-90, 90) deg"
        )
    if t_in + t_out > length:
        raise InputError(f"ramp + ramp_out = {t_in + t_out:g} s must not exceed duration {length:g} s")

    time = _grid(length, fs)
    w_ang = 2.0 * math.pi * freq
    arg = np.outer(time, w_ang) + phi
    g = amp * np.sin(arg)
    gd = amp * w_ang * np.cos(arg)
    gdd = -(w_ang**2) * g
    w = np.ones_like(time)
    wd = np.zeros_like(time)
    wdd = np.zeros_like(time)
    if t_in > 0.0:
        w, wd, wdd = _smoothstep(time, t_in)
    if t_out > 0.0:
        v, vd, vdd = _smoothstep(length - time, t_out)
        vd = -vd  # d/dt of w(T - t)
        w, wd, wdd = w * v, wd * v + w * vd, wdd * v + 2.0 * wd * vd + w * vdd
    q = w[:, None] * g
    qd = wd[:, None] * g + w[:, None] * gd
    qdd = wdd[:, None] * g + 2.0 * wd[:, None] * gd + w[:, None] * gdd
    vel, acc = _pose_derivatives(q, qd, qdd)
    return Trajectory(time, q, vel, acc, name=name)


# --------------------------------------------------------------------------------------------
# user data
# --------------------------------------------------------------------------------------------


def _second_difference(t: FloatArray, q: FloatArray) -> FloatArray:
    """Three-point second derivative of ``q`` (``(N, m)``) on the grid ``t``, ends extrapolated."""
    h1 = (t[1:-1] - t[:-2])[:, None]
    h2 = (t[2:] - t[1:-1])[:, None]
    inner = 2.0 * (h1 * q[2:] - (h1 + h2) * q[1:-1] + h2 * q[:-2]) / (h1 * h2 * (h1 + h2))
    if inner.shape[0] == 1:
        return np.repeat(inner, 3, axis=0)
    first = inner[0] + (inner[0] - inner[1]) * (t[0] - t[1]) / (t[1] - t[2])
    last = inner[-1] + (inner[-1] - inner[-2]) * (t[-1] - t[-2]) / (t[-2] - t[-3])
    return np.concatenate([first[None], inner, last[None]], axis=0)


def from_samples(
    time: ArrayLike,
    poses: ArrayLike,
    *,
    method: Literal["spline", "gradient"] = "spline",
    name: str = "samples",
) -> Trajectory:
    """A :class:`Trajectory` from sampled poses; velocities and accelerations by differentiation.

    The six pose coordinates are differentiated in time, then the angle rates are mapped to the
    platform-frame ``omega = E theta_dot`` and ``alpha = E theta_ddot + dE/dt theta_dot``.

    - ``method="spline"`` (default): a cubic interpolating spline per coordinate (SciPy
      ``CubicSpline``, not-a-knot ends) through every sample; rates are its first and second
      derivatives at the samples (velocity error ``O(h^3)``, acceleration ``O(h^2)`` for smooth
      data). The spline passes through noise too: filter noisy data first.
    - ``method="gradient"``: finite differences. Velocity: ``numpy.gradient`` (central, one-sided
      second-order at the ends). Acceleration: the three-point second difference, linearly
      extrapolated to the two end samples. Both ``O(h^2)`` on a uniform grid; on an uneven grid
      the acceleration is first order in the change of spacing.

    The samples need not be equally spaced. Angles must be continuous (not wrapped to +-pi).

    Args:
        time: ``(N,)`` strictly increasing instants [s], ``N >= 3``.
        poses: ``(N, 6)`` poses ``(x, y, z, theta_x, theta_y, theta_z)`` from neutral: world-frame
            position [m], XYZ Euler angles of ``R = Rx Ry Rz`` [rad].
        method: ``"spline"`` or ``"gradient"``.
        name: label.

    Returns:
        The :class:`Trajectory`, at the given instants.

    Raises:
        ShapeError: wrong shapes, or fewer than 3 samples. InputError: non-finite values, time not
            strictly increasing, an angle jump of more than pi between samples, an unknown method.
    """
    t = _array("time", time, (None,), "s")
    n = t.shape[0]
    if n < 3:
        raise ShapeError(f"from_samples needs at least 3 samples, got time of shape {t.shape}")
    q = _array("poses", poses, (n, 6), "m, rad")
    if np.any(np.diff(t) <= 0.0):
        k = int(np.argmax(np.diff(t) <= 0.0))
        raise InputError(
            f"time must be strictly increasing [s]; sample {k + 1} ({t[k + 1]:g} s) does not follow "
            f"sample {k} ({t[k]:g} s)"
        )
    jumps = np.abs(np.diff(q[:, 3:], axis=0))
    if np.any(jumps > math.pi):
        k, j = (int(i) for i in np.argwhere(jumps > math.pi)[0])
        raise InputError(
            f"{DOF_NAMES[3 + j]} jumps by {jumps[k, j]:g} rad between samples {k} and {k + 1} "
            f"(more than pi: wrapped angles? unwrap them, e.g. numpy.unwrap)"
        )
    if method == "spline":
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(t, q, axis=0, bc_type="not-a-knot")
        qd = spline(t, 1)
        qdd = spline(t, 2)
    elif method == "gradient":
        qd = np.gradient(q, t, axis=0, edge_order=2)
        qdd = _second_difference(t, q)
    else:
        raise InputError(f"method must be 'spline' or 'gradient', got {method!r}")
    vel, acc = _pose_derivatives(q, qd, qdd)
    return Trajectory(t, q, vel, acc, name=name)


def demanded_motions(req: Requirements | Design, *, sample_rate: float = 1000.0) -> list[Trajectory]:
    """Every basic motion the requirements demand, both ways, and the combined motion of all DOF.

    A basic motion goes from neutral to one extreme of a DOF's range and back (SPEC §6); DOFs with
    a zero rate or a zero side of the range are left out; the combined motion moves every DOF
    that has a positive side at once (phase-synchronised).
    """
    req = _requirements(req)
    motions = []
    for j, dof in enumerate(DOF_NAMES):
        if req.velocity_max[j] <= 0:
            continue
        for direction in (+1, -1):
            extreme = req.pose_max[j] if direction > 0 else req.pose_min[j]
            if extreme != 0.0:
                motions.append(basic_motion(req, dof, sample_rate=sample_rate, direction=direction))
    moving = [d for j, d in enumerate(DOF_NAMES) if req.velocity_max[j] > 0 and req.pose_max[j] > 0]
    if len(moving) > 1:
        motions.append(combined_motion(req, moving, sample_rate=sample_rate, name="combined"))
    return motions


NAMED_MOTIONS = (*DEFAULT_MOTIONS, "combined")
"""Motion names the report, the simulation and the viewer know: the six basic motions and all six
DOF combined."""


def motion_names(names: Sequence[str] | None) -> list[str]:
    """The motion names asked for (all of :data:`NAMED_MOTIONS` for None), checked up front."""
    chosen = list(NAMED_MOTIONS) if names is None else list(names)
    for name in chosen:
        if name not in NAMED_MOTIONS:
            raise InputError(f"unknown motion {name!r}; choose from {', '.join(NAMED_MOTIONS)}")
    return chosen


def named_motion(requirements: Requirements | Design, name: str, *, sample_rate: float = 1000.0) -> Trajectory:
    """The motion called ``name``: a basic motion (:func:`basic_motion`, towards ``pose_max``) or
    ``"combined"`` (:func:`combined_motion` of all six DOF, phase-synchronised)."""
    if name == "combined":
        return combined_motion(requirements, list(DEFAULT_MOTIONS), sample_rate=sample_rate, name="combined")
    if name not in DEFAULT_MOTIONS:
        raise InputError(f"unknown motion {name!r}; choose from {', '.join(NAMED_MOTIONS)}")
    return basic_motion(requirements, name, sample_rate=sample_rate, name=name)
