"""stewart-pin: design electro-hydraulic Stewart platforms with closed-loop dynamics on Pinocchio."""

from stewart_pin.design import (
    Design,
    HexagonGeometry,
    JointLayout,
    JointLimits,
    LegBodies,
    MovingBody,
    Requirements,
    Solid,
    load_design,
    paper_design,
)
from stewart_pin.errors import (
    ConvergenceError,
    DesignError,
    GeometryError,
    HydraulicsError,
    InputError,
    ShapeError,
    StewartError,
    UnreachablePoseError,
)
from stewart_pin.model import StewartPlatform

__all__ = [
    "ConvergenceError",
    "Design",
    "DesignError",
    "GeometryError",
    "HexagonGeometry",
    "HydraulicsError",
    "InputError",
    "JointLayout",
    "JointLimits",
    "LegBodies",
    "MovingBody",
    "Requirements",
    "ShapeError",
    "Solid",
    "StewartError",
    "StewartPlatform",
    "UnreachablePoseError",
    "load_design",
    "paper_design",
]
