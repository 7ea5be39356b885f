"""Joint centres by the exact collinear construction (SPEC §1), checked against the definitions."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from stewart_pin.design import HexagonGeometry
from stewart_pin.geometry import hexagon_angles, joint_centres


def _world(c, pts):
    return pts + c.neutral_position


@pytest.mark.parametrize("ts_base,ts_disc", [(10, 10), (3, 25), (40, 12)])
def test_collinear_construction(paper, ts_base, ts_disc):
    g = dataclasses.replace(paper.geometry, base_half_angle=math.radians(ts_base),
                            platform_half_angle=math.radians(ts_disc))
    c = joint_centres(dataclasses.replace(paper, geometry=g))
    b, big_b = c.base_stub_ends, c.base
    big_t, t = _world(c, c.platform), _world(c, c.platform_stub_ends)
    # stub ends on their circles; t_i plane at z_q0 above the B_i plane (z = 0)
    assert np.allclose(np.hypot(b[:, 0], b[:, 1]), g.base_radius)
    assert np.allclose(np.hypot(t[:, 0], t[:, 1]), g.platform_radius)
    assert np.allclose(big_b[:, 2], 0.0) and np.allclose(t[:, 2], g.neutral_height)
    # B_i circle centred on the origin
    assert np.allclose(big_b.mean(axis=0), 0.0, atol=1e-15)
    # stubs of the given length, and b, B, T, t on one straight line in that order
    assert np.allclose(np.linalg.norm(big_b - b, axis=1), g.base_stub_length)
    assert np.allclose(np.linalg.norm(t - big_t, axis=1), g.platform_stub_length)
    for pts in (big_b, big_t):
        cross = np.cross(t - b, pts - b)
        assert np.abs(cross).max() < 1e-14
    s = np.einsum("ij,ij->i", big_t - big_b, t - b)
    assert np.all(s > 0)
    # stub axes are unit vectors along the leg
    assert np.allclose(c.base_stub_axes, (t - b) / np.linalg.norm(t - b, axis=1)[:, None])
    assert np.allclose(c.platform_stub_axes, -c.base_stub_axes)


def test_hexagon_angles_follow_the_paper():
    ts = math.radians(10)
    disc = np.degrees(hexagon_angles(ts, base=False))
    base = np.degrees(hexagon_angles(ts, base=True))
    assert np.allclose(disc, [-10, 10, 110, 130, 230, 250])
    assert np.allclose(base, [-50, 50, 70, 170, 190, 290])


def test_platform_frame_sits_at_the_mass_centre(paper):
    c = joint_centres(paper)
    mass, com, _ = paper.moving_body.mass_properties()
    # the platform frame origin is the combined mass centre: the solids' mass centre, measured
    # from the platform frame, is zero
    assert np.allclose(c.body_origin + com, 0.0, atol=1e-15)
    assert np.allclose(c.neutral_position[:2], 0.0) and c.neutral_position[2] > paper.geometry.neutral_height


def test_all_legs_congruent(paper):
    c = joint_centres(paper)
    assert np.ptp(c.neutral_lengths) < 1e-14


def test_separate_theta_s_changes_only_its_side(paper):
    g = dataclasses.replace(paper.geometry, base_half_angle=math.radians(20))
    c1, c2 = joint_centres(paper), joint_centres(dataclasses.replace(paper, geometry=g))
    assert not np.allclose(c1.base_stub_ends, c2.base_stub_ends)
    assert np.allclose(c1.platform_stub_ends[:, :2], c2.platform_stub_ends[:, :2])
    assert isinstance(paper.geometry, HexagonGeometry)
