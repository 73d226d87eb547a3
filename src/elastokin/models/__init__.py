"""Kinematic models of the platform, all with one interface (see :class:`KinematicModel`).

:data:`MODELS` is the model registry: the name each model answers to (``--model NAME``,
``check(..., model="linear")``) → its class.  :func:`register_model` adds one (e.g. a
subpackage's own model) without touching this module.

The built-in models are imported on first use (``MODELS["nonlinear"]``, ``models.LinearModel``):
their modules compile or load numba kernels, and a command that is refused for bad input, or
that needs one model, should not pay for all three (≈ 0.5 s of import, docs/limits.md).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping

from .base import UNSOLVED, FKResult, IKResult, KinematicModel, Status, status_array, status_mask

#: Where the built-in models and their companions live: name → module (imported on first access).
_LAZY = {
    "RigidModel": "elastokin.models.rigid",
    "LinearModel": "elastokin.models.linear",
    "PlatformStiffness": "elastokin.models.linear",
    "NonlinearModel": "elastokin.models.nonlinear",
    "ChainSolution": "elastokin.models.nonlinear",
    "Tracker": "elastokin.models.nonlinear",
}


class ModelRegistry(Mapping[str, type[KinematicModel]]):
    """The model registry: a read-only mapping ``name`` → :class:`KinematicModel` subclass.

    A built-in model is listed by name and its module imported on the first lookup of that name;
    names, ``in`` and ``sorted(MODELS)`` import nothing.  Add models with :func:`register_model`.
    """

    def __init__(self, builtin: dict[str, str]):
        self._entries: dict[str, type[KinematicModel] | str] = dict(builtin)

    def __getitem__(self, name: str) -> type[KinematicModel]:
        entry = self._entries[name]
        if isinstance(entry, str):
            entry = self._entries[name] = getattr(importlib.import_module(_LAZY[entry]), entry)
        return entry

    def __contains__(self, name: object) -> bool:  # Mapping's would import the model
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"ModelRegistry({', '.join(self._entries)})"

    def _add(self, cls: type[KinematicModel]) -> None:
        self._entries[cls.name] = cls


#: Model registry: ``name`` → class; every entry takes the platform as its first argument.
MODELS = ModelRegistry({"rigid": "RigidModel", "linear": "LinearModel", "nonlinear": "NonlinearModel"})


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
    MODELS._add(cls)
    return cls


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))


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
    "ModelRegistry",
    "register_model",
]
