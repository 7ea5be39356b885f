"""The design search: from requirements to a buildable design and a parts list (SPEC §8).

The paper's simultaneous nested search over geometry and commercially available parts, made
fast by staging:

1. **Kinematic screen**, vectorised across geometry candidates and poses: Sobol candidates of
   ``(r_b, r_t, theta_s base, theta_s disc, z_q0)`` inside the bounds, checked against a dense
   sampling of the demanded range (the 3^6 grid of corners, edges and faces, Sobol interior and
   surface points): the stroke needed, buildability (the shortest leg must not be shorter than
   the closed length of a catalogue cylinder with that stroke), joint angles within limits, the
   IK Jacobian's conditioning bounded.
2. **Dynamics and hydraulics** for the best survivors over the basic motions and a combined
   worst case (all six DOF at once): platform forces by Newton-Euler through the IK Jacobian
   (massless legs; vectorised over samples), then for each supply pressure the smallest
   cylinder that gives the force, the smallest valve that passes the flow with the command and
   pressure margins (the vectorised pressure/command solve, friction included), and the pump.
3. **Rank** by pump power (then footprint, the base radius), and **verify** the best
   alternatives through the full pipeline (Pinocchio multibody model with the chosen leg bodies,
   friction, valve solve) at 1 kHz; the first that is feasible with the margins is chosen.

Stages 1 and 2 can run in local processes (``jobs``) or on a Dask cluster (``scheduler``).
"""

from __future__ import annotations

import math
import sys
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.stats import qmc

from stewart_pin.design import Design, HexagonGeometry, LegBodies
from stewart_pin.errors import RequirementsError
from stewart_pin.geometry import hexagon_joint_centres
from stewart_pin.hydraulics.parts import BAR, LPM, StribeckFriction, Supply
from stewart_pin.hydraulics.solve import solve_chamber_pressures
from stewart_pin.kinematics import Kinematics, leg_feature_map, pose_features
from stewart_pin.requirements import CylinderOption, DesignRequirements, PumpOption, ValveOption
from stewart_pin.trajectory import demanded_motions
from stewart_pin.workspace import sample_pose_range

__all__ = ["SCREEN_CHECKS", "KinematicScreen", "PartsChoice", "SearchResult", "screen_kinematics", "search",
           "write_search", "build_design", "newton_euler_forces"]

SCREEN_CHECKS = (
    "stroke beyond the catalogue's longest",
    "not buildable (shortest leg below the closed length)",
    "universal joint angle over its limit",
    "spherical joint angle over its limit",
    "Jacobian conditioning over its bound",
)
"""The kinematic screen's constraints, in the order they are counted."""

GRAVITY = np.array([0.0, 0.0, -9.81])


# -- stage 1: kinematic screen ----------------------------------------------------------------------


def _candidates(reqs: DesignRequirements) -> np.ndarray:
    """``(C, 5)`` Sobol geometry candidates ``(r_b, r_t, theta_s base, theta_s disc, z_q0)`` [m, rad]."""
    bounds = np.array(reqs.bounds.as_rows())
    n = reqs.settings.candidates
    u = qmc.Sobol(5, scramble=True, seed=reqs.settings.seed).random(n)
    return bounds[:, 0] + u * (bounds[:, 1] - bounds[:, 0])


def _geometry(reqs: DesignRequirements, c: Sequence[float]) -> HexagonGeometry:
    return HexagonGeometry(float(c[0]), float(c[1]), float(c[2]), float(c[3]), float(c[4]), reqs.stub_length,
                           reqs.stub_length)


def _centres(reqs: DesignRequirements, c: Sequence[float]):
    g = _geometry(reqs, c)
    return hexagon_joint_centres(g, reqs.moving_body(g.platform_radius))


@dataclass(frozen=True, eq=False)
class KinematicScreen:
    """Stage-1 results per candidate (SI).

    Attributes:
        candidates: ``(C, 5)`` geometry variables.
        min_lengths, max_lengths: ``(C,)`` shortest / longest leg over the sampled range [m].
        max_universal, max_spherical: ``(C,)`` largest joint angles [rad].
        condition: ``(C,)`` worst scaled Jacobian condition number over the range's corners.
        failed: ``(C, 5)`` bool, one column per :data:`SCREEN_CHECKS`.
        poses: how many poses were sampled per candidate.
    """

    candidates: np.ndarray
    min_lengths: np.ndarray
    max_lengths: np.ndarray
    max_universal: np.ndarray
    max_spherical: np.ndarray
    condition: np.ndarray
    failed: np.ndarray
    poses: int

    @property
    def passed(self) -> np.ndarray:
        return ~self.failed.any(axis=1)


def _screen_chunk(args) -> dict[str, np.ndarray]:
    """Kinematic screen of a chunk of candidates against all poses (the parallel work unit).

    Per candidate one (18 x 13) matrix maps the pose features to the six leg vectors; the joint
    angles come from the smallest cosine between the leg axis and each stub over the poses
    (``arccos`` of that, once per leg), so the per-pose work is a matrix product and a handful
    of element-wise operations.
    """
    reqs, cands, poses, corner_poses = args
    feats = pose_features(poses)
    corner_feats = pose_features(corner_poses)
    k = len(cands)
    maps = np.zeros((k, 18, 13))
    stub_maps = np.zeros((k, 18, 9))
    base_axes = np.zeros((k, 3, 6, 1))
    platform_points = np.zeros((k, 6, 3))
    for n, c in enumerate(cands):
        jc = _centres(reqs, c)
        platform_points[n] = jc.platform
        maps[n] = leg_feature_map(jc)
        for j in range(3):
            stub_maps[n, 6 * j:6 * j + 6, 3 * j:3 * j + 3] = -jc.platform_stub_axes  # T -> t direction, world
        base_axes[n] = jc.base_stub_axes.T[:, :, None]
    legs = (maps @ feats).reshape(k, 3, 6, -1)
    lengths = np.sqrt(legs[:, 0] ** 2 + legs[:, 1] ** 2 + legs[:, 2] ** 2)
    inv = 1.0 / lengths
    cos_u = (legs[:, 0] * base_axes[:, 0] + legs[:, 1] * base_axes[:, 1] + legs[:, 2] * base_axes[:, 2]) * inv
    stub = (stub_maps @ feats[:9]).reshape(k, 3, 6, -1)
    cos_s = (legs[:, 0] * stub[:, 0] + legs[:, 1] * stub[:, 1] + legs[:, 2] * stub[:, 2]) * inv
    # scaled IK-Jacobian condition over the range's corners: rows (k_i, r_i x R^T k_i)
    cl = (maps @ corner_feats).reshape(k, 3, 6, -1)
    axis = cl / np.sqrt(cl[:, 0] ** 2 + cl[:, 1] ** 2 + cl[:, 2] ** 2)[:, None]  # (k, 3, 6, P)
    rot = corner_feats[:9].reshape(3, 3, -1)  # R[j, m] per pose
    body = np.einsum("jmp,kjip->kmip", rot, axis)  # R^T k, (k, 3, 6, P)
    r = platform_points.transpose(0, 2, 1)[..., None] / np.linalg.norm(platform_points, axis=2).mean(axis=1)[
        :, None, None, None]
    ang = np.stack([r[:, 1] * body[:, 2] - r[:, 2] * body[:, 1], r[:, 2] * body[:, 0] - r[:, 0] * body[:, 2],
                    r[:, 0] * body[:, 1] - r[:, 1] * body[:, 0]], axis=1)
    jac = np.concatenate([axis, ang], axis=1).transpose(0, 3, 2, 1)  # (k, P, 6 legs, 6)
    sv = np.linalg.svd(jac, compute_uv=False)
    cond = (sv[..., 0] / np.maximum(sv[..., -1], 1e-300)).max(axis=1)
    return {"min_lengths": lengths.min(axis=(1, 2)), "max_lengths": lengths.max(axis=(1, 2)),
            "max_universal": np.arccos(np.clip(cos_u.min(axis=(1, 2)), -1.0, 1.0)),
            "max_spherical": np.arccos(np.clip(cos_s.min(axis=(1, 2)), -1.0, 1.0)),
            "condition": cond}


def _corner_poses(reqs: DesignRequirements) -> np.ndarray:
    lo, hi = np.array(reqs.requirements.pose_min), np.array(reqs.requirements.pose_max)
    grid = np.stack(np.meshgrid(*[np.array([lo[j], hi[j]]) for j in range(6)], indexing="ij"), -1).reshape(-1, 6)
    return np.vstack([np.zeros((1, 6)), grid])


def _span_ok(reqs: DesignRequirements, min_len: np.ndarray, max_len: np.ndarray):
    """Per candidate: (some cylinder has the stroke, some cylinder is buildable for the span)."""
    stroke_ok = np.zeros(len(min_len), bool)
    build_ok = np.zeros(len(min_len), bool)
    for cyl in reqs.catalogue.cylinders:
        for n in range(len(min_len)):
            stroke_ok[n] |= cyl.stroke_for(max_len[n] - min_len[n] + reqs.settings.stroke_margin) is not None
            build_ok[n] |= _stroke_and_closed(reqs, cyl, min_len[n], max_len[n])[0] is not None
    return stroke_ok, build_ok


def _kinematic_score(reqs: DesignRequirements, screen: KinematicScreen, idx: np.ndarray) -> np.ndarray:
    """A cheap proxy for pump power used to pick which survivors go to the dynamics stage.

    The pump flow scales with the legs' speeds and the cylinder area the forces need; both grow
    with the Jacobian's conditioning and the stroke. The proxy is the stroke needed times the
    condition number (smaller is better); the dynamics stage ranks on the real pump power.
    """
    return (screen.max_lengths[idx] - screen.min_lengths[idx]) * screen.condition[idx]


def screen_kinematics(reqs: DesignRequirements, *, mapper: Callable | None = None, chunk: int = 64,
                      poses: np.ndarray | None = None) -> KinematicScreen:
    """Stage 1 over all candidates (see the module docstring)."""
    cands = _candidates(reqs)
    if poses is None:
        poses = sample_pose_range(reqs.requirements, interior=1024, surface=768, seed=reqs.settings.seed)
    corners = _corner_poses(reqs)
    chunks = [(reqs, cands[i:i + chunk], poses, corners) for i in range(0, len(cands), chunk)]
    parts = list((mapper or map)(_screen_chunk, chunks))
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    stroke_ok, build_ok = _span_ok(reqs, out["min_lengths"], out["max_lengths"])
    lim = reqs.joint_limits
    failed = np.column_stack([
        ~stroke_ok,
        stroke_ok & ~build_ok,
        out["max_universal"] > lim.universal,
        out["max_spherical"] > lim.spherical,
        out["condition"] > reqs.settings.max_condition,
    ])
    return KinematicScreen(cands, out["min_lengths"], out["max_lengths"], out["max_universal"],
                           out["max_spherical"], out["condition"], failed, len(poses))


# -- stage 2: dynamics, hydraulics, parts -----------------------------------------------------------


@dataclass(frozen=True)
class PartsChoice:
    """A geometry with its parts and what it costs (SI)."""

    candidate: tuple[float, ...]
    supply_pressure: float
    cylinder: CylinderOption
    stroke: float
    closed_length: float
    valve: ValveOption
    pump: PumpOption
    peak_pump_flow: float
    pump_power: float
    """``p_p * peak pump flow`` [W] (the ranking key)."""
    peak_force: float
    command_margin: float
    """Smallest ``e_max - |e|`` over the screen motions [V]."""

    @property
    def footprint(self) -> float:
        """Base radius ``r_b`` [m] (the tie-break)."""
        return self.candidate[0]


@dataclass(frozen=True)
class CandidateOutcome:
    """Stage-2 result of one geometry: its cheapest parts choice, or why none works."""

    index: int
    choice: PartsChoice | None
    reasons: tuple[str, ...] = ()


def newton_euler_forces(kin: Kinematics, mass: float, com: np.ndarray, inertia: np.ndarray, poses: np.ndarray,
                        velocities: np.ndarray, accelerations: np.ndarray):
    """Cylinder forces with massless legs, ``f = J^-T W`` (vectorised), and leg speeds.

    ``W = (F, M)``: ``F = m (a_c - g)`` in the world frame, ``M = I alpha + omega x I omega +
    c x (R^T F)`` about the platform origin in the platform frame (it pairs with the platform-frame
    angular velocity), ``a_c = a + R (alpha x c + omega x (omega x c))``.
    """
    jac = kin.jacobian(poses)
    rot = kin.inverse_kinematics(poses).rotations
    w, al = velocities[:, 3:], accelerations[:, 3:]
    a_c = accelerations[:, :3] + np.einsum("nij,nj->ni", rot, np.cross(al, com) + np.cross(w, np.cross(w, com)))
    force = mass * (a_c - GRAVITY)
    iw = w @ inertia.T
    moment = al @ inertia.T + np.cross(w, iw) + np.cross(com, np.einsum("nji,nj->ni", rot, force))
    wrench = np.concatenate([force, moment], axis=1)
    forces = np.linalg.solve(np.transpose(jac, (0, 2, 1)), wrench[..., None])[..., 0]
    speeds = np.einsum("nij,nj->ni", jac, velocities)
    return forces, speeds


def _choose_parts(args) -> CandidateOutcome:
    """Stage 2 for one geometry candidate (the parallel work unit)."""
    reqs, index, cand, box_lengths, motions = args
    g = _geometry(reqs, cand)
    body = reqs.moving_body(g.platform_radius)
    jc = hexagon_joint_centres(g, body)
    kin = Kinematics(jc)
    mass, com, inertia = body.mass_properties()
    com = jc.body_origin + com
    poses = np.concatenate([m.poses for m in motions])
    vel = np.concatenate([m.velocities for m in motions])
    acc = np.concatenate([m.accelerations for m in motions])
    forces, speeds = newton_euler_forces(kin, mass, com, inertia, poses, vel, acc)
    s = reqs.settings
    reasons: list[str] = []
    best: PartsChoice | None = None
    push, pull = float(forces.max()), float(-forces.min())
    for p_s in reqs.supply_pressures:
        supply = Supply(supply_pressure=p_s, return_pressure=reqs.return_pressure)
        for cyl in reqs.catalogue.cylinders:
            if cyl.pressure_rating < p_s:
                reasons.append("cylinder pressure rating below the supply pressure")
                continue
            # necessary force check at standstill with the pressure margins
            usable = p_s - reqs.return_pressure - 2 * s.pressure_margin
            if push > usable * cyl.bore_area or pull > usable * cyl.annulus_area:
                reasons.append("no cylinder gives the force at the supply pressure")
                continue
            stroke, closed = _stroke_and_closed(reqs, cyl, *box_lengths)
            if stroke is None:
                reasons.append("not buildable with this cylinder (stroke or closed length)")
                continue
            cylinder = cyl.cylinder(stroke, closed, friction=StribeckFriction())
            chosen_valve = None
            for valve_opt in reqs.catalogue.valves:
                valve = valve_opt.valve()
                hyd = solve_chamber_pressures(forces, speeds, cylinder, valve, supply)
                m = hyd.margins
                if (m.command.min() >= s.command_margin * valve.max_command and m.supply.min() >= s.pressure_margin
                        and m.cavitation.min() >= s.pressure_margin):
                    chosen_valve = (valve_opt, hyd)
                    break
            if chosen_valve is None:
                reasons.append("no valve passes the flow within the command and pressure margins")
                continue
            valve_opt, hyd = chosen_valve
            q_peak = float(hyd.q_supply.sum(axis=1).max())
            pump = next((p for p in reqs.catalogue.pumps if p.flow >= q_peak and p.max_pressure >= p_s), None)
            if pump is None:
                reasons.append("no pump delivers the flow at the supply pressure")
                break
            choice = PartsChoice(tuple(float(x) for x in cand), p_s, cyl, stroke, closed, valve_opt, pump, q_peak,
                                 p_s * q_peak, max(push, pull), float(hyd.margins.command.min()))
            if best is None or choice.pump_power < best.pump_power:
                best = choice
            break  # the smallest cylinder that works at this pressure
    return CandidateOutcome(index, best, tuple(dict.fromkeys(reasons)) if best is None else ())


def _stroke_and_closed(reqs: DesignRequirements, cyl: CylinderOption, shortest: float, longest: float):
    """Stroke and closed length for a cylinder serving leg lengths ``[shortest, longest]`` [m].

    The shortest catalogue stroke covering the span plus the stroke margin, centred on the span;
    (None, None) when the series has no such stroke or the closed length it needs (stroke + dead
    length) does not fit under the shortest leg.
    """
    span = longest - shortest
    stroke = cyl.stroke_for(span + reqs.settings.stroke_margin)
    if stroke is None:
        return None, None
    closed = shortest - (stroke - span) / 2
    if closed < stroke + cyl.dead_length:
        return None, None
    return stroke, closed


# -- stage 3 and the result -------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Verified:
    choice: PartsChoice
    design: Design
    feasible: bool
    margins: dict[str, tuple[float, str]]
    findings: list[str]


@dataclass(frozen=True, eq=False)
class SearchResult:
    """What the search found (SI). ``design`` is the chosen design, or None if nothing works."""

    requirements: DesignRequirements
    design: Design | None
    choice: PartsChoice | None
    margins: dict[str, tuple[float, str]]
    alternatives: list[PartsChoice]
    verified: list[Verified]
    stage_counts: dict[str, int]
    screen_rejections: dict[str, int]
    dynamics_rejections: dict[str, int]
    timings: dict[str, float]
    closest: dict[str, Any] = field(default_factory=dict)

    def parts_list(self) -> list[tuple[str, str]]:
        """``(part, description)`` rows in edge units."""
        c = self.choice
        if c is None:
            return []
        return [
            ("cylinders (6)", f"{c.cylinder.name}: bore {c.cylinder.bore * 1e3:g} mm, rod {c.cylinder.rod * 1e3:g} mm, "
                              f"stroke {c.stroke * 1e3:.0f} mm, closed length {c.closed_length * 1e3:.1f} mm "
                              f"(joint centre to joint centre), rated {c.cylinder.pressure_rating / BAR:g} bar"),
            ("valves (6)", f"{c.valve.name}: {c.valve.nominal_flow / LPM:g} L/min at {c.valve.rated_drop / BAR:g} bar, "
                           f"+/-{c.valve.max_command:g} V"),
            ("power pack", f"{c.pump.name}: {c.pump.flow / LPM:g} L/min, up to {c.pump.max_pressure / BAR:g} bar; "
                           f"set to {c.supply_pressure / BAR:g} bar"),
            ("universal joints (6)", f"at least {math.degrees(self.requirements.joint_limits.universal):g} deg"),
            ("spherical joints (6)", f"at least {math.degrees(self.requirements.joint_limits.spherical):g} deg"),
        ]

    def summary(self) -> str:
        lines = [f"requirements: {self.requirements.name}"]
        lines.append("stages: " + ", ".join(f"{k} {v}" for k, v in self.stage_counts.items()))
        if self.screen_rejections:
            lines.append("kinematic screen rejections (a candidate can fail several): " + ", ".join(
                f"{k}: {v}" for k, v in self.screen_rejections.items()))
        if self.dynamics_rejections:
            lines.append("dynamics-stage rejections: " + ", ".join(f"{k}: {v}" for k, v in
                                                                    self.dynamics_rejections.items()))
        if self.choice is None:
            lines.append("no design meets every requirement")
            if self.closest:
                lines.append(f"closest candidate: {self.closest}")
            return "\n".join(lines)
        c = self.choice
        g = self.design.geometry
        lines.append(f"chosen: r_b {g.base_radius * 1e3:.0f} mm, r_t {g.platform_radius * 1e3:.0f} mm, theta_s "
                     f"{math.degrees(g.base_half_angle):.1f}/{math.degrees(g.platform_half_angle):.1f} deg, z_q0 "
                     f"{g.neutral_height * 1e3:.0f} mm; supply {c.supply_pressure / BAR:g} bar; peak pump flow "
                     f"{c.peak_pump_flow / LPM:.1f} L/min, pump power {c.pump_power / 1e3:.2f} kW")
        lines += [f"  {part}: {text}" for part, text in self.parts_list()]
        lines.append("margins (full pipeline, every motion):")
        for name, (value, unit) in self.margins.items():
            scale, u = {"m": (1e3, "mm"), "rad": (180 / math.pi, "deg"), "Pa": (1 / BAR, "bar")}.get(unit, (1, unit))
            lines.append(f"  {name}: {value * scale:.3g} {u}")
        lines.append("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in self.timings.items()))
        return "\n".join(lines)


def build_design(reqs: DesignRequirements, choice: PartsChoice) -> Design:
    """The :class:`Design` of a parts choice (leg bodies from the chosen cylinder's size)."""
    g = _geometry(reqs, choice.candidate)
    cylinder = choice.cylinder.cylinder(choice.stroke, choice.closed_length, friction=StribeckFriction())
    valve = choice.valve.valve()
    return Design(
        geometry=g,
        moving_body=reqs.moving_body(g.platform_radius),
        legs=LegBodies.for_cylinder(cylinder),
        cylinder=cylinder,
        valve=valve,
        supply=Supply(supply_pressure=choice.supply_pressure, return_pressure=reqs.return_pressure),
        joint_limits=reqs.joint_limits,
        requirements=reqs.requirements,
        name=f"searched design for {reqs.name}",
        assumptions=(
            f"found by stewart-pin's design search from {reqs.source}",
            f"cylinder {choice.cylinder.name}, valve {choice.valve.name}, pump {choice.pump.name} from "
            f"{reqs.catalogue.source}",
            "leg bodies: LegBodies.for_cylinder defaults for the chosen cylinder",
            "friction: Stribeck defaults (placeholders for standard seals)",
        ),
    )


def _verify(args) -> Verified:
    reqs, choice = args
    from stewart_pin.evaluate import evaluate
    from stewart_pin.model import StewartPlatform

    design = build_design(reqs, choice)
    platform = StewartPlatform(design)
    s = reqs.settings
    margins: dict[str, tuple[float, str]] = {}
    findings: list[str] = []
    for traj in demanded_motions(reqs.requirements):
        ev = evaluate(platform, traj)
        findings += [f"{traj.name}: {f}" for f in ev.findings]
        for name, (value, unit) in ev.margins.items():
            if name not in margins or value < margins[name][0]:
                margins[name] = (value, unit)
    ok = (not findings and margins["command"][0] >= s.command_margin * design.valve.max_command * 0.999
          and margins["supply pressure"][0] >= 0 and margins["cavitation (return pressure)"][0] >= 0)
    return Verified(choice, design, ok, margins, findings)


def _mapper(jobs: int, scheduler: str | None):
    """A map function and a closer: builtin map, a process pool, or a Dask client."""
    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise RequirementsError("the Dask backend needs the optional extra: pip install 'stewart-pin[dask]'") \
                from None
        client = Client(scheduler)

        def dmap(fn, items):
            return client.gather(client.map(fn, list(items), pure=False))

        return dmap, client.close
    if jobs and jobs > 1:
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(max_workers=jobs)
        return (lambda fn, items: list(pool.map(fn, list(items)))), pool.shutdown
    return (lambda fn, items: list(map(fn, items))), (lambda: None)


class _Bar:
    def __init__(self, enabled: bool):
        self.enabled, self.t0 = enabled, _time.perf_counter()

    def __call__(self, stage: int, text: str) -> None:
        if self.enabled:
            filled = "#" * (6 * stage) + "." * (6 * (3 - stage))
            sys.stderr.write(f"\r[{filled}] stage {stage}/3 {text:<60.60s} {_time.perf_counter() - self.t0:6.1f} s")
            if stage == 3:
                sys.stderr.write("\n")
            sys.stderr.flush()


def search(reqs: DesignRequirements, *, jobs: int = 1, scheduler: str | None = None,
           progress: bool = False) -> SearchResult:
    """Run the staged search (see the module docstring) and return a :class:`SearchResult`.

    Raises:
        RequirementsError: when no candidate survives a stage; the message names the constraint
            that cannot be met and the closest candidate.
    """
    bar = _Bar(progress)
    mapper, close = _mapper(jobs, scheduler)
    timings: dict[str, float] = {}
    try:
        t0 = _time.perf_counter()
        bar(0, f"kinematic screen of {reqs.settings.candidates} candidates")
        screen = screen_kinematics(reqs, mapper=mapper)
        timings["kinematic screen"] = _time.perf_counter() - t0
        rejections = {name: int(screen.failed[:, j].sum()) for j, name in enumerate(SCREEN_CHECKS)}
        survivors = np.flatnonzero(screen.passed)
        counts = {"candidates": len(screen.candidates), "kinematic survivors": int(survivors.size)}
        if survivors.size == 0:
            raise RequirementsError(_no_survivor_message(reqs, screen))
        bar(1, f"{survivors.size} kinematic survivors")
        t0 = _time.perf_counter()
        motions = demanded_motions(reqs.requirements, sample_rate=reqs.settings.screen_sample_rate)
        order = survivors[np.argsort(_kinematic_score(reqs, screen, survivors))]
        kept = order[: reqs.settings.kept_for_dynamics]
        counts["taken to dynamics"] = int(kept.size)
        outcomes = mapper(_choose_parts, [(reqs, int(i), screen.candidates[i],
                                           (float(screen.min_lengths[i]), float(screen.max_lengths[i])), motions)
                                          for i in kept])
        timings["dynamics and parts"] = _time.perf_counter() - t0
        choices = [o.choice for o in outcomes if o.choice is not None]
        dyn_rej: dict[str, int] = {}
        for o in outcomes:
            for r in o.reasons:
                dyn_rej[r] = dyn_rej.get(r, 0) + 1
        counts["with parts"] = len(choices)
        if not choices:
            raise RequirementsError("no geometry survives the dynamics stage: " + "; ".join(
                f"{k} ({v} candidates)" for k, v in dyn_rej.items()) + _closest_dynamics(reqs, screen, kept))
        choices.sort(key=lambda c: (c.pump_power, c.footprint))
        bar(2, f"{len(choices)} with parts; verifying the best {reqs.settings.verified}")
        t0 = _time.perf_counter()
        verified: list[Verified] = []
        chosen = None
        for start in range(0, len(choices), reqs.settings.verified):
            batch = choices[start:start + reqs.settings.verified]
            results = mapper(_verify, [(reqs, c) for c in batch])
            verified += results
            chosen = next((v for v in results if v.feasible), None)
            if chosen is not None or start + reqs.settings.verified >= 3 * reqs.settings.verified:
                break
        timings["verification"] = _time.perf_counter() - t0
        counts["verified"] = len(verified)
        counts["verified feasible"] = sum(v.feasible for v in verified)
        bar(3, "done" if chosen else "no alternative passed verification")
        return SearchResult(reqs, chosen.design if chosen else None, chosen.choice if chosen else None,
                            chosen.margins if chosen else {}, choices, verified, counts, rejections, dyn_rej, timings)
    finally:
        close()


def _no_survivor_message(reqs: DesignRequirements, screen: KinematicScreen) -> str:
    fails = {name: int(screen.failed[:, j].sum()) for j, name in enumerate(SCREEN_CHECKS)}
    worst = max(fails, key=fails.get)
    # the closest candidate: fewest failed checks, then the smallest joint-angle excess
    lim = reqs.joint_limits
    excess = (np.maximum(screen.max_universal - lim.universal, 0) + np.maximum(screen.max_spherical - lim.spherical, 0))
    best = int(np.lexsort((excess, screen.failed.sum(axis=1)))[0])
    c = screen.candidates[best]
    failed = [SCREEN_CHECKS[j] for j in np.flatnonzero(screen.failed[best])]
    return (f"no geometry candidate reaches the demanded range within the limits; the constraint that fails most "
            f"is '{worst}' ({fails[worst]} of {len(screen.candidates)} candidates). Closest candidate: r_b "
            f"{c[0] * 1e3:.0f} mm, r_t {c[1] * 1e3:.0f} mm, theta_s {math.degrees(c[2]):.1f}/"
            f"{math.degrees(c[3]):.1f} deg, z_q0 {c[4] * 1e3:.0f} mm, failing {', '.join(failed)} (universal "
            f"{math.degrees(screen.max_universal[best]):.1f} deg of {math.degrees(lim.universal):g}, spherical "
            f"{math.degrees(screen.max_spherical[best]):.1f} deg of {math.degrees(lim.spherical):g}, stroke needed "
            f"{(screen.max_lengths[best] - screen.min_lengths[best]) * 1e3:.0f} mm)")


def _closest_dynamics(reqs, screen, kept) -> str:
    if len(kept) == 0:
        return ""
    c = screen.candidates[kept[0]]
    return (f". Closest candidate: r_b {c[0] * 1e3:.0f} mm, r_t {c[1] * 1e3:.0f} mm, theta_s "
            f"{math.degrees(c[2]):.1f}/{math.degrees(c[3]):.1f} deg, z_q0 {c[4] * 1e3:.0f} mm")


def result_to_dict(result: SearchResult) -> dict[str, Any]:
    """A JSON-ready account of the search (edge units labelled in the keys)."""
    def choice_row(c: PartsChoice) -> dict[str, Any]:
        return {"base_radius_mm": c.candidate[0] * 1e3, "platform_radius_mm": c.candidate[1] * 1e3,
                "base_half_angle_deg": math.degrees(c.candidate[2]),
                "platform_half_angle_deg": math.degrees(c.candidate[3]), "neutral_height_mm": c.candidate[4] * 1e3,
                "supply_bar": c.supply_pressure / BAR, "cylinder": c.cylinder.name, "stroke_mm": c.stroke * 1e3,
                "closed_length_mm": c.closed_length * 1e3, "valve": c.valve.name, "pump": c.pump.name,
                "peak_pump_flow_lpm": c.peak_pump_flow / LPM, "pump_power_kW": c.pump_power / 1e3,
                "peak_force_N": c.peak_force, "command_margin_V": c.command_margin}

    return {
        "requirements": result.requirements.name,
        "stage_counts": result.stage_counts,
        "screen_rejections": result.screen_rejections,
        "dynamics_rejections": result.dynamics_rejections,
        "chosen": choice_row(result.choice) if result.choice else None,
        "parts_list": dict(result.parts_list()),
        "margins_SI": {k: {"value": v, "unit": u} for k, (v, u) in result.margins.items()},
        "alternatives": [choice_row(c) for c in result.alternatives[:20]],
        "verified": [{**choice_row(v.choice), "feasible": v.feasible, "findings": v.findings[:5]}
                     for v in result.verified],
        "timings_s": result.timings,
    }


def write_search(result: SearchResult, out) -> list:
    """Write the search's results to folder ``out``; returns the paths written.

    ``design.toml`` (the chosen design: ``load_design`` reads it and ``stewart-pin report
    --design`` evaluates it), ``search.md`` (parts list, margins, stage counts, rejections),
    ``search.json`` (the same, machine-readable) and ``alternatives.csv`` (the ranked alternatives).
    """
    import csv
    import json
    from pathlib import Path

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    if result.design is not None:
        paths.append(result.design.save(out / "design.toml"))
    data = result_to_dict(result)
    (out / "search.json").write_text(json.dumps(data, indent=2))
    paths.append(out / "search.json")
    lines = [f"# Design search: {result.requirements.name}", "", "```", result.summary(), "```", ""]
    if result.choice is not None:
        lines += ["## Parts list", "", "| part | choice |", "|---|---|"]
        lines += [f"| {part} | {text} |" for part, text in result.parts_list()]
        lines += ["", "## Margins left (full pipeline, every basic motion and the combined motion)", "",
                  "| constraint | margin |", "|---|---:|"]
        for name, (value, unit) in result.margins.items():
            scale, u = {"m": (1e3, "mm"), "rad": (180 / math.pi, "deg"), "Pa": (1 / BAR, "bar")}.get(unit, (1, unit))
            lines.append(f"| {name} | {value * scale:.3g} {u} |")
    lines += ["", "## What limits the design", "", "Kinematic screen (candidates failing each constraint; a candidate "
              "can fail several):", ""]
    lines += [f"- {k}: {v}" for k, v in result.screen_rejections.items()]
    if result.dynamics_rejections:
        lines += ["", "Dynamics stage (geometries without a working parts choice, by reason):", ""]
        lines += [f"- {k}: {v}" for k, v in result.dynamics_rejections.items()]
    (out / "search.md").write_text("\n".join(lines) + "\n")
    paths.append(out / "search.md")
    rows = data["alternatives"]
    if rows:
        with open(out / "alternatives.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        paths.append(out / "alternatives.csv")
    return paths
