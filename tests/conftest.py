"""Shared fixtures: the paper's design and platform (built once per session), a seeded RNG."""

from __future__ import annotations

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.model import StewartPlatform

# Demanded range of the paper's case, used to draw random poses inside it [m, rad].
PAPER_HALF_RANGE = np.array([0.05, 0.05, 0.15, np.radians(10), np.radians(10), np.radians(10)])


@pytest.fixture(scope="session")
def paper():
    return sp.paper_design()


@pytest.fixture(scope="session")
def platform(paper):
    return StewartPlatform(paper)


@pytest.fixture
def rng():
    return np.random.default_rng(20131218)


def random_poses(rng, n, scale=1.0):
    """Poses uniformly inside the paper's demanded box (times ``scale``)."""
    return rng.uniform(-1.0, 1.0, (n, 6)) * PAPER_HALF_RANGE * scale


def random_motion(rng, n):
    """Random (poses, velocities, accelerations) at the paper's rates [SI]."""
    poses = random_poses(rng, n)
    vel = rng.normal(size=(n, 6)) * np.array([0.3, 0.3, 0.3, 0.35, 0.35, 0.35])
    acc = rng.normal(size=(n, 6)) * np.array([3.0, 3.0, 3.0, 3.5, 3.5, 3.5])
    return poses, vel, acc
