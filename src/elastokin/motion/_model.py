"""Which kinematic model the motion layer uses when none is given."""

from __future__ import annotations

from ..errors import ConfigError
from ..models import MODELS, KinematicModel
from ..platform import Platform


def default_model_name() -> str:
    """``"nonlinear"`` when that model is in the registry (``elastokin.models.MODELS``), else ``"linear"``."""
    return "nonlinear" if "nonlinear" in MODELS else "linear"


def model_name(model) -> str:
    """The registry name of ``model`` (an instance, a name in MODELS, or None: the default), without
    building it: the functions that take a model check their input first, then build it."""
    if model is None:
        return default_model_name()
    if isinstance(model, str):
        if model not in MODELS:
            raise ConfigError(f"unknown model {model!r}; available: {', '.join(sorted(MODELS))}")
        return model
    if isinstance(model, KinematicModel):
        return model.name
    raise ConfigError(f"model must be a KinematicModel, a name ({', '.join(sorted(MODELS))}) or None, got {model!r}")


def check_platform(platform) -> None:
    """ConfigError unless ``platform`` is a :class:`~elastokin.platform.Platform`."""
    if not isinstance(platform, Platform):
        raise ConfigError(f"expected a Platform (see elastokin.load_platform), got {type(platform).__name__}")


def resolve_model(platform: Platform, model) -> KinematicModel:
    """A model instance for ``platform``: an instance (checked), a name in MODELS, or None (default)."""
    check_platform(platform)
    name = model_name(model)
    if not isinstance(model, KinematicModel):
        return MODELS[name](platform)
    if model.platform != platform:
        raise ConfigError(
            f"the model was built for platform {model.platform.name!r} ({model.platform.source}), "
            f"not for the platform passed ({platform.name!r}, {platform.source})"
        )
    return model
