"""Kinematic models of the platform, all with one interface (see :class:`KinematicModel`).

:data:`MODELS` is the model registry: the name each model answers to (``--model NAME``,
``check(..., model="linear")``) → its class.  :func:`register_model` adds one (e.g. a
subpackage's own model) without touching this module.
"""

from .base import UNSOLVED, FKResult, IKResult, KinematicModel, Status, status_array, status_mask
from .linear import LinearModel, PlatformStiffness
from .nonlinear import ChainSolution, NonlinearModel, Tracker
from .rigid import RigidModel

#: Model registry: ``name`` → class; every entry takes the platform as its first argument.
MODELS: dict[str, type[KinematicModel]] = {}


def register_model(cls: type[KinematicModel]) -> type[KinematicModel]:
    """Add a :class:`KinematicModel` subclass to :data:`MODELS` under its ``name``; returns it.

    Raises
    ------
    ValueError
        The class has no ``name``, or another class is registered under it.
    """
    if not (isinstance(cls, type) and issubclass(cls, KinematicModel) and cls.name):
        raise ValueError(f"register_model needs a KinematicModel subclass with a name, got {cls!r}")
    if MODELS.get(cls.name, cls) is not cls:
        raise ValueError(f"a model named {cls.name!r} is already registered ({MODELS[cls.name].__name__})")
    MODELS[cls.name] = cls
    return cls


for _cls in (RigidModel, LinearModel, NonlinearModel):
    register_model(_cls)
del _cls

__all__ = [
    "KinematicModel",
    "IKResult",
    "FKResult",
    "Status",
    "UNSOLVED",
    "status_array",
    "status_mask",
    "LinearModel",
    "PlatformStiffness",
    "RigidModel",
    "NonlinearModel",
    "ChainSolution",
    "Tracker",
    "MODELS",
    "register_model",
]
