"""The hydraulic plant of one leg: regularised valve flows, chamber pressure dynamics, power terms.

Everything here is vectorised over any leading shape (legs, samples, solver columns) and
shared by the platform simulation (:mod:`stewart_pin.simulation.core`) and the single-leg rig
(:func:`single_leg_derivatives`, a cylinder pushing a mass along its axis, used to check the
hydraulic natural frequency).

Signs and units follow :mod:`stewart_pin.hydraulics.valve` (SI: Pa gauge, m^3/s, V, N, m/s):
a positive valve input opens supply -> bottom and top -> return (extension); ``q_b`` is the net
inflow into the bottom (cap-end) chamber, ``q_t`` the net outflow from the top (rod-end)
chamber; a positive piston speed extends the leg; the leg force on the mechanism is
``f = p_b A_b - p_t A_t - F_f(v)`` (SPEC §5 force balance, friction opposing the motion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from stewart_pin.hydraulics.parts import Cylinder, Supply, Valve
from stewart_pin.hydraulics.valve import ValveFlows
from stewart_pin.simulation.parameters import PlantParameters

__all__ = [
    "regularised_sqrt",
    "EdgeFlows",
    "edge_flows",
    "chamber_derivatives",
    "leg_force",
    "single_leg_derivatives",
]

FloatArray = npt.NDArray[np.float64]


def regularised_sqrt(pressure_drop: npt.ArrayLike, transition_pressure: float) -> FloatArray:
    """The orifice law's pressure term, regularised near zero drop [sqrt(Pa)].

    ``sgn(dp) sqrt(|dp|)`` for ``|dp| >= p_tr``; below, ``sqrt(p_tr) x (5 - x^2) / 4`` with
    ``x = dp / p_tr`` — odd, monotonic, and equal to the square root in value and slope at
    ``|dp| = p_tr`` (see :class:`~stewart_pin.simulation.parameters.PlantParameters`).

    Args:
        pressure_drop: ``dp`` [Pa], any shape.
        transition_pressure: ``p_tr`` [Pa], > 0.
    """
    dp = np.asarray(pressure_drop, dtype=float)
    x = dp / transition_pressure
    small = np.abs(x) < 1.0
    root = np.copysign(np.sqrt(np.abs(dp)), dp)
    cubic = math.sqrt(transition_pressure) * 0.25 * x * (5.0 - x * x)
    return np.where(small, cubic, root)


@dataclass(frozen=True, eq=False)
class EdgeFlows:
    """Flows over the four metering edges of a valve [m^3/s] and what they are made of.

    Edge order (arrows as in :mod:`stewart_pin.hydraulics.valve`): ``P->B``, ``B->R``, ``P->T``,
    ``T->R``; each flow is positive along its arrow. Edge ``j`` passes
    ``q_j = c_j s(dp_j)`` with ``s`` the regularised square root (:func:`regularised_sqrt`),
    ``dp_j`` its pressure drop along the arrow, and ``c_j = c_v u + c_l``: the extension edges
    (P->B, T->R) open by ``u+ = max(s - e0, 0)``, the retraction edges (P->T, B->R) by
    ``u- = max(-s - e0, 0)`` for the valve input ``s`` (command or spool position).
    """

    flows: FloatArray
    """``(4, ...)`` ``q_j`` [m^3/s]."""
    roots: FloatArray
    """``(4, ...)`` ``s(dp_j)`` [sqrt(Pa)]."""
    drops: FloatArray
    """``(4, ...)`` ``dp_j`` [Pa]."""
    opening_extend: FloatArray
    """``u+`` [V]."""
    opening_retract: FloatArray
    """``u-`` [V]."""
    flow_coefficient: float
    """``c_v`` [m^3/(s V sqrt(Pa))]."""
    leakage_coefficient: float
    """``c_l`` [m^3/(s sqrt(Pa))]."""

    @property
    def supply_to_bottom(self) -> FloatArray:
        """P->B [m^3/s]."""
        return self.flows[0]

    @property
    def bottom_to_return(self) -> FloatArray:
        """B->R [m^3/s]."""
        return self.flows[1]

    @property
    def supply_to_top(self) -> FloatArray:
        """P->T [m^3/s]."""
        return self.flows[2]

    @property
    def top_to_return(self) -> FloatArray:
        """T->R [m^3/s]."""
        return self.flows[3]

    @property
    def bottom(self) -> FloatArray:
        """Net inflow into the bottom chamber ``P->B - B->R`` [m^3/s]."""
        return self.flows[0] - self.flows[1]

    @property
    def top(self) -> FloatArray:
        """Net outflow from the top chamber ``T->R - P->T`` [m^3/s]."""
        return self.flows[3] - self.flows[2]

    @property
    def supply(self) -> FloatArray:
        """Flow drawn from the pump line ``P->B + P->T`` [m^3/s]."""
        return self.flows[0] + self.flows[2]

    @property
    def return_(self) -> FloatArray:
        """Flow into the tank line ``T->R + B->R`` [m^3/s]."""
        return self.flows[3] + self.flows[1]

    def as_valve_flows(self, command: npt.ArrayLike, dead_band: float) -> ValveFlows:
        """The same flows as a :class:`~stewart_pin.hydraulics.valve.ValveFlows` (for ``.leakage``)."""
        q = self.flows
        return ValveFlows(q[0], q[2], q[3], q[1], np.asarray(command, dtype=float), dead_band)

    def dissipation(self) -> tuple[FloatArray, FloatArray]:
        """Power dissipated by the valve [W]: ``(throttling, leakage)``.

        Each edge dissipates ``q_j dp_j = (c_v u + c_l) s(dp_j) dp_j``; the throttling (metering)
        part is the opening's, ``c_v [u+ (s_1 dp_1 + s_4 dp_4) + u- (s_2 dp_2 + s_3 dp_3)]``, the
        leakage part the leakage coefficient's, ``c_l sum_j s_j dp_j``. Both are >= 0 because
        ``s(dp) dp >= 0``.
        """
        w = self.roots * self.drops
        throttling = self.flow_coefficient * (self.opening_extend * (w[0] + w[3])
                                              + self.opening_retract * (w[1] + w[2]))
        return throttling, self.leakage_coefficient * w.sum(axis=0)


def edge_flows(valve_input: npt.ArrayLike, p_bottom: npt.ArrayLike, p_top: npt.ArrayLike, valve: Valve,
               supply: Supply, transition_pressure: float) -> EdgeFlows:
    """Valve edge flows with the regularised orifice law (SPEC §5 otherwise).

    Args:
        valve_input: the valve's command (or spool position) ``s`` [V]; the edges open by
            ``max(+-s - e0, 0)`` and always leak with ``c_l``. Values beyond ``+-e_max`` are
            used as given (saturate before calling).
        p_bottom: bottom chamber pressure [Pa, gauge].
        p_top: top chamber pressure [Pa, gauge].
        valve: the valve.
        supply: supply and return pressures.
        transition_pressure: ``p_tr`` of :func:`regularised_sqrt` [Pa].
    """
    s = np.asarray(valve_input, dtype=float)
    p_b = np.asarray(p_bottom, dtype=float)
    p_t = np.asarray(p_top, dtype=float)
    p_p, p_r = supply.supply_pressure, supply.return_pressure
    shape = np.broadcast_shapes(s.shape, p_b.shape, p_t.shape)
    drops = np.empty((4,) + shape)
    drops[0] = p_p - p_b
    drops[1] = p_b - p_r
    drops[2] = p_p - p_t
    drops[3] = p_t - p_r
    e0, c_v, c_l = valve.dead_band, valve.flow_coefficient, valve.leakage_coefficient
    u_ext = np.maximum(s - e0, 0.0)
    u_ret = np.maximum(-s - e0, 0.0)
    roots = regularised_sqrt(drops, transition_pressure)
    coef = np.empty((4,) + shape)
    coef[0] = c_v * u_ext + c_l
    coef[1] = c_v * u_ret + c_l
    coef[2] = coef[1]
    coef[3] = coef[0]
    return EdgeFlows(flows=coef * roots, roots=roots, drops=drops, opening_extend=np.broadcast_to(u_ext, shape),
                     opening_retract=np.broadcast_to(u_ret, shape), flow_coefficient=c_v, leakage_coefficient=c_l)


def chamber_derivatives(flows: EdgeFlows, p_bottom: npt.ArrayLike, p_top: npt.ArrayLike,
                        piston_position: npt.ArrayLike, piston_speed: npt.ArrayLike, cylinder: Cylinder,
                        plant: PlantParameters) -> tuple[FloatArray, FloatArray]:
    """Pressure rates of the two chambers [Pa/s] (see :class:`PlantParameters`).

    ``dp_b/dt = beta / V_b (q_b - A_b v - q_i)``, ``dp_t/dt = beta / V_t (-q_t + A_t v + q_i)``
    with ``V_b = V_b0 + A_b x``, ``V_t = V_t0 + A_t (s - x)``, ``q_i = C_i (p_b - p_t)``.

    Args:
        flows: the valve's flows at these pressures (:func:`edge_flows`).
        p_bottom, p_top: chamber pressures [Pa].
        piston_position: ``x = l - closed_length`` [m].
        piston_speed: ``dx/dt`` [m/s] (positive extends).
        cylinder: areas and stroke.
        plant: bulk modulus, dead volumes, piston leakage.
    """
    x = np.asarray(piston_position, dtype=float)
    v = np.asarray(piston_speed, dtype=float)
    vb, vt = plant.chamber_volumes(cylinder, x)
    q_i = plant.cross_piston_leakage * (np.asarray(p_bottom, dtype=float) - np.asarray(p_top, dtype=float))
    beta = plant.bulk_modulus
    dpb = beta / vb * (flows.bottom - cylinder.bore_area * v - q_i)
    dpt = beta / vt * (-flows.top + cylinder.annulus_area * v + q_i)
    return dpb, dpt


def leg_force(p_bottom: npt.ArrayLike, p_top: npt.ArrayLike, piston_speed: npt.ArrayLike,
              cylinder: Cylinder) -> FloatArray:
    """Force the cylinder gives the mechanism ``p_b A_b - p_t A_t - F_f(v)`` [N] (positive extends)."""
    p_b = np.asarray(p_bottom, dtype=float)
    p_t = np.asarray(p_top, dtype=float)
    return p_b * cylinder.bore_area - p_t * cylinder.annulus_area - cylinder.friction.force(piston_speed)


def single_leg_derivatives(state: npt.ArrayLike, command: npt.ArrayLike, *, mass: float, cylinder: Cylinder,
                           valve: Valve, supply: Supply, plant: PlantParameters,
                           external_force: npt.ArrayLike = 0.0) -> FloatArray:
    """Time derivative of a single-leg rig: a cylinder pushing a mass along its own axis.

    The state is ``(x, v, p_b, p_t)`` (piston position from the cap end [m], speed [m/s],
    chamber pressures [Pa]) along the first axis, any trailing shape; the mass obeys
    ``m dv/dt = p_b A_b - p_t A_t - F_f(v) + F_ext`` (no gravity unless in ``external_force``)
    and the chambers follow :func:`chamber_derivatives` with the valve at ``command`` [V]
    (used as the valve's input directly: saturate it before calling).

    Args:
        state: ``(4, ...)`` ``(x, v, p_b, p_t)``.
        command: valve command [V], broadcast against the trailing shape.
        mass: moving mass [kg].
        cylinder, valve, supply, plant: the hydraulics.
        external_force: force on the mass along the extension direction [N].

    Returns:
        ``(4, ...)`` ``(dx/dt, dv/dt, dp_b/dt, dp_t/dt)`` [m/s, m/s^2, Pa/s, Pa/s].
    """
    y = np.asarray(state, dtype=float)
    x, v, p_b, p_t = y[0], y[1], y[2], y[3]
    flows = edge_flows(command, p_b, p_t, valve, supply, plant.transition_pressure)
    dpb, dpt = chamber_derivatives(flows, p_b, p_t, x, v, cylinder, plant)
    acc = (leg_force(p_b, p_t, v, cylinder) + np.asarray(external_force, dtype=float)) / mass
    return np.stack(np.broadcast_arrays(v, acc, dpb, dpt))
