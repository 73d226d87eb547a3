"""One result vocabulary: the Status enum and the masks built on it."""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin.conventions import QUANTITIES
from elastokin.models import UNSOLVED, Status, status_mask


def test_status_members_equal_their_strings():
    # a StrEnum: code that still compares with (or produces) the strings keeps working
    assert Status.OK == "ok" and Status("not-converged") is Status.NOT_CONVERGED
    assert {s.value for s in Status} == {"ok", "unreachable", "stroke", "not-converged", "singular"}
    assert [s.solved for s in Status] == [True, False, True, False, False]
    assert Status.OK.error is None and issubclass(Status.STROKE.error, ek.LimitError)
    assert issubclass(Status.UNREACHABLE.error, ek.UnreachablePoseError)


def test_status_mask_accepts_members_and_plain_strings():
    status = np.array([Status.OK, "unreachable", Status.SINGULAR, "stroke"], dtype=object).reshape(2, 2)
    np.testing.assert_array_equal(status_mask(status, UNSOLVED), [[False, True], [True, False]])


def test_models_produce_status_members(platform):
    """Rigid and linear results hold Status members; stroke, unreachable and ok in one batch."""
    poses = np.array([[0, 0, 0, 0, 0, 0], [0, 0, 500, 0, 0, 0], [40, 0, 0, 0, 0, 0]], float)
    res = ek.RigidModel(platform).solve_inverse(poses)
    assert all(isinstance(s, Status) for s in res.status)
    assert list(res.status) == [Status.OK, Status.UNREACHABLE, Status.STROKE]
    np.testing.assert_array_equal(res.solved, [True, False, True])
    lin = ek.LinearModel(platform).solve_inverse(poses[[0, 2]])
    assert list(lin.status) == [Status.OK, Status.STROKE]


def test_check_solvable_uses_the_status(platform):
    res = ek.check(platform, [[0, 0, 0, 0, 0, 0], [0, 0, 500, 0, 0, 0]], model="rigid")
    np.testing.assert_array_equal(res.violated["solvable"], [False, True])
    assert res.status[1] is Status.UNREACHABLE


def test_same_names_and_units_for_the_same_quantity(platform):
    """The extras every model reports are in the result vocabulary, with the shapes it names."""
    res = ek.LinearModel(platform, actuator_compliance=math.inf).solve_inverse(np.zeros((2, 6)))
    for key, value in res.extras.items():
        assert key in QUANTITIES
    assert res.extras["flexure_stress"].shape == (2, 6, 2) and res.extras["rail_force"].shape == (2, 6)


def test_fea_forward_payload_keyword_is_the_deprecated_wrench(platform):
    with pytest.raises(ek.ConfigError, match="wrench= only"):
        ek.fea.forward(platform, np.zeros(6), wrench=np.zeros(6), payload=np.zeros(6))


def test_model_registry_lives_in_models():
    from elastokin.models import MODELS, register_model

    assert ek.MODELS is MODELS and set(MODELS) == {"rigid", "linear", "nonlinear"}
    assert register_model(ek.LinearModel) is ek.LinearModel  # re-registering the same class is a no-op

    class Clash(ek.LinearModel):
        name = "linear"

    with pytest.raises(ValueError, match="already registered"):
        register_model(Clash)
    with pytest.raises(ValueError, match="KinematicModel subclass"):
        register_model(dict)


def test_conventions_name_axes_once():
    from elastokin import conventions as c
    from elastokin.motion.io import CSV_HEADER

    assert CSV_HEADER == ("t",) + c.POSE_AXES + c.ACTUATORS
    assert c.pose_labels()[3] == "rx [deg]" and c.axis_index("rz") == 5
    with pytest.raises(ek.ConfigError, match="unknown pose axis 'w'"):
        c.axis_index("w")
