"""Kinematic models of the platform, all with one interface (see :class:`KinematicModel`)."""

from .base import FKResult, IKResult, KinematicModel
from .linear import LinearModel, PlatformStiffness
from .nonlinear import ChainSolution, NonlinearModel, Tracker
from .rigid import RigidModel

__all__ = [
    "KinematicModel", "IKResult", "FKResult", "LinearModel", "PlatformStiffness", "RigidModel",
    "NonlinearModel", "ChainSolution", "Tracker",
]
