"""Options of a named model (``model_options``) for the functions that build one model per platform.

``ek.calibrate`` builds a model for every parameter set it tries and the sweeps one per variant;
they take the model by name (``"nonlinear"``) and its constructor's keyword arguments as a
mapping (``{"shear": True}``), checked here once, before any work, so that a misspelt option is a
:class:`~elastokin.errors.ConfigError` naming the options the model accepts, not a ``TypeError``
from deep inside a fit or a Dask worker.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from functools import partial

from .errors import ConfigError


def accepted_options(model: str) -> tuple[str, ...]:
    """Keyword arguments the constructor of ``MODELS[model]`` takes besides the platform."""
    from .models import MODELS

    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    params = inspect.signature(MODELS[model]).parameters.values()
    return tuple(p.name for p in params if p.kind in kinds and p.name != "platform")


def check_model_options(model: str, options) -> dict:
    """A validated copy of ``options`` for the model named ``model``.

    Parameters
    ----------
    model : str
        A name in ``elastokin.MODELS``.
    options : mapping of str to value, or None
        Keyword arguments of the model's constructor (None: none).

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        An unknown model, ``options`` not a mapping, or an option the model does not take (the
        message lists the ones it does).  Option *values* are checked by the model's
        constructor (:func:`model_factory` builds one to check them).
    """
    from .models import MODELS

    if model not in MODELS:
        raise ConfigError(f"model must be one of {', '.join(map(repr, sorted(MODELS)))}, got {model!r}")
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ConfigError(
            f"model_options must be a mapping of option name to value, e.g. {{'shear': True}}, "
            f"got {type(options).__name__}"
        )
    accepted = accepted_options(model)
    unknown = [key for key in options if key not in accepted]
    if unknown:
        raise ConfigError(
            f"model {model!r} has no option {', '.join(map(repr, unknown))}; it accepts "
            f"{', '.join(accepted) if accepted else 'none'}"
        )
    return dict(options)


def model_factory(model: str, options, platform=None):
    """``platform -> MODELS[model](platform, **options)``, with ``options`` checked.

    With ``platform`` given, one model is built for it at once, so that a bad option value
    (e.g. ``{"shear": "yes"}``) raises the model's :class:`~elastokin.errors.ConfigError` here.
    """
    from .models import MODELS

    factory = partial(MODELS[model], **check_model_options(model, options))
    if platform is not None:
        factory(platform)
    return factory


__all__ = ["accepted_options", "check_model_options", "model_factory"]
