"""Platform descriptions: the built-in, TOML round trip, and clear errors for bad configs."""

import math
import re
import tomllib

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main

GOOD = ek.load_platform("hou-6pss").to_toml()


def _write(tmp_path, text, name="p.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_builtin_matches_table_one(platform):
    assert "hou-6pss" in ek.builtin_platforms()
    assert ek.DEFAULT_PLATFORM == "hou-6pss"
    for leg in platform.legs:
        assert (leg.lower_flexure.length, leg.rod.length, leg.upper_flexure.length) == (13.0, 74.0, 13.0)
        assert (leg.lower_flexure.diameter, leg.rod.diameter) == (1.0, 10.0)
        assert leg.lower_flexure.material.youngs_modulus == 130000.0
        assert leg.rod.material.youngs_modulus == 70000.0
        assert leg.lower_flexure.material.density == 8100.0 and leg.rod.material.density == 2700.0
    # the fitted layout: upper joints ≈ on a 25 mm radius (Table I: 50 mm diameter) at the
    # 15° pattern, lower joints ≈ on a 90.75 mm radius in the base plane
    r_up = np.hypot(*platform.platform_joints[:, :2].T)
    np.testing.assert_allclose(r_up, 25.0, atol=0.01)
    angles = np.degrees(np.arctan2(platform.platform_joints[:, 1], platform.platform_joints[:, 0])) % 360
    np.testing.assert_allclose(angles, [15, 105, 135, 225, 255, 345], atol=1e-6)
    np.testing.assert_allclose(np.hypot(*platform.base_joints[:, :2].T), 90.75, atol=0.01)
    np.testing.assert_allclose(platform.base_joints[:, 2], 0.0)
    np.testing.assert_allclose(
        np.linalg.norm(platform.upper_joints_home - platform.base_joints, axis=1), 100.0, atol=1e-6
    )


def test_round_trip_through_toml(platform, tmp_path):
    again = ek.load_platform(_write(tmp_path, platform.to_toml()))
    assert again.legs == platform.legs
    assert again.home == platform.home
    assert again.materials == platform.materials


def test_home_is_derived_when_omitted(platform, tmp_path):
    data = tomllib.loads(GOOD)
    del data["home"]
    derived = ek.platform_from_dict(data)
    assert derived.home[2] == pytest.approx(platform.home[2], abs=1e-6)


def test_arrays_are_read_only(platform):
    with pytest.raises(ValueError):
        platform.base_joints[0, 0] = 1.0


def test_strengths_are_optional(platform):
    assert platform.material("beryllium_bronze").yield_strength == 1000.0
    assert platform.material("duralumin").yield_strength is None
    data = tomllib.loads(GOOD)
    del data["materials"]["beryllium_bronze"]["yield_strength"]
    assert ek.platform_from_dict(data).material("beryllium_bronze").yield_strength is None


BAD = {
    "missing key": (lambda t: t.replace('name = "hou-6pss"', ""), "missing key 'name'"),
    "unknown key": (lambda t: t.replace("[home]", "colour = 3\n[home]"), "unknown key 'colour'"),
    "unknown leg key": (
        lambda t: t.replace("[[legs]]\n", "[[legs]]\nstiffnes = 1\n", 1),
        "unknown key 'stiffnes' in [[legs]] entry 1",
    ),
    "five legs": (lambda t: t[: t.rindex("[[legs]]")], "exactly 6 [[legs]] entries, found 5"),
    "zero direction": (
        lambda t: t.replace("direction = [1.0, 0.0, 0.0]", "direction = [0.0, 0.0, 0.0]", 1),
        "direction has zero length",
    ),
    "inconsistent home": (
        lambda t: re.sub(r"position = \[[^\]]*\]", "position = [0.0, 0.0, 83.0]", t),
        "not straight at home",
    ),
    "negative modulus": (
        lambda t: t.replace("youngs_modulus = 130000.0", "youngs_modulus = -1.0"),
        "youngs_modulus (MPa) must be positive",
    ),
    "bad poisson": (
        lambda t: t.replace("poisson_ratio = 0.3\n", "poisson_ratio = 0.7\n"),
        "poisson_ratio = 0.7 is not physical",
    ),
    "undefined material": (
        lambda t: t.replace('material = "duralumin"', 'material = "steel"', 1),
        "material 'steel' is not defined",
    ),
    "bad stroke": (lambda t: t.replace("stroke = [-12.0, 12.0]", "stroke = [1.0, 12.0]", 1), "min <= 0 <= max"),
    "not toml": (lambda t: t + "\n[[legs\n", "not valid TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_config_is_rejected_with_a_clear_message(case, tmp_path):
    edit, message = BAD[case]
    text = edit(GOOD)
    assert text != GOOD
    path = _write(tmp_path, text)
    with pytest.raises(
        ek.ConfigError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")
    ) as info:
        ek.load_platform(path)
    assert str(path) in str(info.value)  # the message names the file


def test_bad_config_exit_code_two(tmp_path, capsys):
    path = _write(tmp_path, BAD["unknown key"][0](GOOD))
    assert main(["ik", "--pose", "0", "0", "0", "0", "0", "0", "--platform", str(path)]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'colour'" in err and err.count("\n") == 1


def test_unknown_platform_name():
    with pytest.raises(ek.ConfigError, match="neither a built-in"):
        ek.load_platform("no-such-platform")


def test_replace_validates_again(platform):
    with pytest.raises(ek.ConfigError, match="not straight"):
        platform.replace(home=(0.0, 0.0, 90.0))
    assert math.isclose(platform.replace(name="copy").home[2], platform.home[2])
