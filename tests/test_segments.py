"""Legs as chains of segments of any section kind: platform files, rules, and every model.

The platform here is the built-in geometry with its chains rewritten (``segmented``); the
legs stay 100 mm long, so the joint layout closes as before.
"""

import dataclasses
import math
import tomllib

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main
from elastokin.models.linear import chain_compliance
from elastokin.sections import RectangleSection
from elastokin.transforms import adjoint

GOOD = ek.load_platform("hou-6pss").to_toml()
BRONZE, DURAL = "beryllium_bronze", "duralumin"


def leaf(length, width=3.0, thickness=0.25, direction=(0.0, 0.0, 1.0), **extra):
    return {
        "length": length,
        "width": width,
        "thickness": thickness,
        "width_direction": list(direction),
        "material": BRONZE,
        **extra,
    }


def segmented(chain, per_leg=None):
    """The built-in platform's data with every leg's chain replaced by ``chain`` (a list of
    segment tables, base upwards; ``per_leg(i)`` may give leg i's instead)."""
    data = tomllib.loads(GOOD)
    for i, entry in enumerate(data["legs"]):
        for key in ("lower_flexure", "rod", "upper_flexure"):
            del entry[key]
        entry["segments"] = per_leg(i) if per_leg else chain
    return data


LEAF_LEG = [
    leaf(13.0),
    {"length": 74.0, "diameter": 10.0, "material": DURAL, "name": "rod"},
    leaf(13.0, direction=(1.0, 1.0, 0.3)),
]


def test_three_key_shorthand_is_a_three_segment_chain(platform):
    data = segmented(
        [
            {"length": 13.0, "diameter": 1.0, "material": BRONZE, "name": "lower_flexure"},
            {"length": 74.0, "diameter": 10.0, "material": DURAL, "name": "rod"},
            {"length": 13.0, "diameter": 1.0, "material": BRONZE, "name": "upper_flexure"},
        ]
    )
    listed = ek.platform_from_dict(data)
    assert listed.legs == platform.legs  # same segments, same names: the shorthand is the list
    assert listed.to_toml() == GOOD  # written back as the shorthand


def test_round_trip_of_every_kind(tmp_path):
    chain = [
        leaf(10.0, plate=True),
        {"length": 3.0, "diameter": 2.0, "bore": 1.0, "material": BRONZE, "name": "tube"},
        {"length": 60.0, "material": DURAL, "rigid": True, "name": "link"},
        {"length": 14.0, "diameter": 10.0, "material": DURAL},
        leaf(13.0, width=2.0, thickness=0.3, direction=(1.0, 0.0, 0.0)),
    ]
    p = ek.platform_from_dict(segmented(chain))
    seg = p.legs[0].segments
    assert [type(s.section).__name__ if s.section else None for s in seg] == [
        "RectangleSection",
        "TubeSection",
        None,
        "CircularSection",
        "RectangleSection",
    ]
    assert seg[0].section.plate and seg[2].rigid and seg[1].name == "tube" and seg[3].name is None
    path = tmp_path / "p.toml"
    path.write_text(p.to_toml())
    again = ek.load_platform(path)
    assert again.legs == p.legs and again.home == p.home
    assert again.to_toml() == p.to_toml()


def test_design_objects_are_frozen(platform):
    seg = platform.legs[0].segments[0]
    for obj, field in ((seg, "length"), (platform.legs[0], "segments"), (seg.section, "diameter")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, 1.0)
    # the replace forms other modules use keep working
    thick = dataclasses.replace(seg, diameter=1.2)
    assert thick.section.diameter == 1.2 and thick.name == "lower_flexure"
    leg = dataclasses.replace(platform.legs[0], rod=dataclasses.replace(platform.legs[0].rod, length=74.0))
    assert leg == platform.legs[0]


def test_rigid_model_leg_length_is_the_sum_of_its_segments():
    chain = [leaf(5.0), leaf(8.0), {"length": 74.0, "material": DURAL, "rigid": True}, leaf(6.5), leaf(6.5)]
    p = ek.platform_from_dict(segmented(chain))
    assert p.leg_lengths == pytest.approx(np.full(6, 100.0), abs=1e-12)
    s = ek.RigidModel(p).inverse([3.0, 1.0, 2.0, 1.0, -1.0, 2.0])
    s_ref = ek.RigidModel(ek.load_platform()).inverse([3.0, 1.0, 2.0, 1.0, -1.0, 2.0])
    np.testing.assert_array_equal(s, s_ref)  # the same joints and leg lengths: the same inputs


def test_linear_chain_of_segments_is_their_series_composition():
    """A leg of five segments (leaf, tube, rigid link, round rod, crossed leaf): the chain
    compliance at P_i equals each segment's closed-form cantilever compliance in its principal
    frame carried to P_i and summed, written out here (to 1e-12 relative); splitting a segment
    in two changes nothing."""
    chain = [
        leaf(6.0),
        {"length": 7.0, "diameter": 1.6, "bore": 1.0, "material": BRONZE},
        {"length": 30.0, "material": DURAL, "rigid": True},
        {"length": 44.0, "diameter": 10.0, "material": DURAL},
        leaf(13.0, direction=(1.0, 0.0, 0.0)),
    ]
    p = ek.platform_from_dict(segmented(chain))
    C = chain_compliance(p)
    for i, leg in enumerate(p.legs):
        axis, top, expected = p.leg_axes[i], 0.0, np.zeros((6, 6))
        for sg in leg.segments:
            top += sg.length
            if sg.rigid:
                continue
            m, sec = sg.material, sg.section
            frame = sec.principal_frame(axis)
            if isinstance(sec, RectangleSection):  # width direction projected normal to the leg
                w = np.asarray(sec.width_direction) - (np.asarray(sec.width_direction) @ axis) * axis
                np.testing.assert_allclose(frame[:, 0], w / np.linalg.norm(w), atol=1e-15)
            E, Gm, l = m.youngs_modulus, m.shear_modulus, sg.length
            Cb = np.zeros((6, 6))
            Cb[0, 0], Cb[1, 1] = l**3 / (3 * E * sec.i2), l**3 / (3 * E * sec.i1)
            Cb[0, 4] = Cb[4, 0] = l**2 / (2 * E * sec.i2)
            Cb[1, 3] = Cb[3, 1] = -(l**2) / (2 * E * sec.i1)
            Cb[2, 2], Cb[3, 3], Cb[4, 4], Cb[5, 5] = (
                l / (E * sec.area),
                l / (E * sec.i1),
                l / (E * sec.i2),
                l / (Gm * sec.torsion_constant),
            )
            Ad = adjoint(frame, p.base_joints[i] + top * axis - p.upper_joints_home[i])
            expected += Ad @ Cb @ Ad.T
        np.testing.assert_allclose(C[i], expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    split = chain[:-1] + [leaf(5.0, direction=(1.0, 0.0, 0.0)), leaf(8.0, direction=(1.0, 0.0, 0.0))]
    np.testing.assert_allclose(chain_compliance(ek.platform_from_dict(segmented(split))), C, rtol=1e-11, atol=1e-14)


def test_linear_leaf_cantilever_against_the_closed_form():
    """One 100 mm leaf per leg, clamped at the base: at its tip (P_i) a force along the projected
    width direction deflects it F L³/(3EI₂), across the thickness F L³/(3EI₁), a moment along the
    leg twists it T L/(GJ) — with ``plate = true`` the soft bending uses E/(1−ν²).  (To 1e-8
    relative: the built-in joint layout closes a leg to ≈ 1e-7 mm, so the segment's top lies that
    far from P_i, an arm that adds ≈ 1e-9 of the tip compliance.)"""
    w, t, L = 3.0, 0.5, 100.0
    for plate in (False, True):
        p = ek.platform_from_dict(segmented([leaf(L, width=w, thickness=t, direction=(0.3, 0.2, 1.0), plate=plate)]))
        C = chain_compliance(p)
        m = p.material(BRONZE)
        E, nu = m.youngs_modulus, m.poisson_ratio
        sec = p.legs[2].segments[0].section
        for i in range(6):
            a = p.leg_axes[i]
            wd = np.array([0.3, 0.2, 1.0]) - (np.array([0.3, 0.2, 1.0]) @ a) * a
            wd /= np.linalg.norm(wd)
            td = np.cross(a, wd)
            E1 = E / (1 - nu**2) if plate else E
            assert wd @ C[i, :3, :3] @ wd == pytest.approx(L**3 / (3 * E * t * w**3 / 12), rel=1e-8)
            assert td @ C[i, :3, :3] @ td == pytest.approx(L**3 / (3 * E1 * w * t**3 / 12), rel=1e-8)
            assert a @ C[i, 3:, 3:] @ a == pytest.approx(L / (m.shear_modulus * sec.torsion_constant), rel=1e-8)
            assert a @ C[i, :3, :3] @ a == pytest.approx(L / (E * w * t), rel=1e-8)


def test_linear_stress_of_a_rectangle_under_pure_loads():
    """segment_stress of a leaf: σ = N/A + |M1|/W1 + |M2|/W2, τ = T/(α w t²), written out."""
    w, t = 3.0, 0.5
    p = ek.platform_from_dict(
        segmented(
            [
                leaf(13.0, width=w, thickness=t),
                {"length": 74.0, "material": DURAL, "rigid": True},
                leaf(13.0, width=w, thickness=t),
            ]
        )
    )
    lin = ek.LinearModel(p)
    sec = p.legs[0].segments[0].section
    i = 1
    frame = sec.principal_frame(p.leg_axes[i])
    F = np.zeros((1, 6, 6))
    N, M1, M2, T = 20.0, 30.0, -50.0, 15.0  # N, N·mm: force along the axis, moments on P_i
    F[0, i, :3] = N * frame[:, 2]
    F[0, i, 3:] = M1 * frame[:, 0] + M2 * frame[:, 1] + T * frame[:, 2]
    S = lin.segment_stress(F)[0, i]
    sigma = N / (w * t) + abs(M1) / (w * t**2 / 6) + abs(M2) / (t * w**2 / 6)
    tau = T / (sec.alpha * w * t**2)
    assert S[0] == pytest.approx(math.sqrt(sigma**2 + 3 * tau**2), rel=1e-12)
    assert S[2] == pytest.approx(S[0], rel=1e-12)  # no force across the leg: the same moments everywhere
    assert np.isnan(S[1])  # rigid: no stress reported
    np.testing.assert_array_equal(lin._flexure_stress(F)[0, i], S[[0, 2]])


BAD = {
    "zero width": ([leaf(13.0, width=0.0), leaf(87.0)], "segment 1 width (mm) must be positive"),
    "bore too big": (
        [{"length": 50.0, "diameter": 2.0, "bore": 2.0, "material": BRONZE}, leaf(50.0)],
        "segment 1 bore = 2 mm is not smaller than its diameter 2 mm",
    ),
    "two kinds": (
        [{"length": 50.0, "diameter": 2.0, "width": 1.0, "material": BRONZE}, leaf(50.0)],
        "which describe no section kind",
    ),
    "no section": ([{"length": 50.0, "material": BRONZE}, leaf(50.0)], "segment 1 has no section"),
    "plate on a circle": (
        [{"length": 50.0, "diameter": 2.0, "plate": True, "material": BRONZE}, leaf(50.0)],
        "'plate' applies to a rectangle only",
    ),
    "width along the axis": (None, "width_direction is 0.5° from the segment axis"),
    "too many": ([leaf(10.0)] * 9 + [leaf(10.0)], "segments must be a list of 1 to 8 tables"),
    "empty": ([], "segments must be a list of 1 to 8 tables"),
    "all rigid": ([{"length": 100.0, "material": DURAL, "rigid": True}], "has only rigid segments"),
    "not straight": ([leaf(13.0), leaf(80.0)], "not straight at home"),
    "unknown key": ([leaf(13.0, colour=1), leaf(87.0)], "unknown key 'colour' in [[legs]] entry 1 segment 1"),
    "bad name": ([leaf(13.0, name=""), leaf(87.0)], "name must be a non-empty string"),
    "rigid not bool": ([leaf(13.0, rigid=1), leaf(87.0)], "rigid must be true or false"),
}


def _bad_data(case):
    chain, _ = BAD[case]
    if chain is not None:
        return segmented(chain)

    def tilted(i):  # a width direction 0.5° from leg i's axis
        a = ek.load_platform().leg_axes[i]
        n = np.cross(a, [0.0, 0.0, 1.0])
        n /= np.linalg.norm(n)
        d = np.cos(np.radians(0.5)) * a + np.sin(np.radians(0.5)) * n
        return [leaf(50.0, direction=tuple(d)), leaf(50.0)]

    return segmented(None, per_leg=tilted)


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_segments_are_refused_with_one_sentence(case, tmp_path, capsys):
    """Each rule: ConfigError naming the leg and segment and the key, and the fix; the CLI exits 2
    with that one sentence."""
    data = _bad_data(case)
    message = BAD[case][1]
    with pytest.raises(ek.ConfigError) as info:
        ek.platform_from_dict(data, source="bad.toml")
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith("bad.toml: ")
    assert "entry 1" in text or "leg 1" in text, text  # names the leg
    path = tmp_path / "bad.toml"
    path.write_text(_toml(data))
    assert main(["ik", "--pose", "0", "0", "0", "0", "0", "0", "--platform", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def _toml(data) -> str:
    """A minimal TOML writer for the platform data (tables, arrays of tables, inline segment tables)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, str):
            return '"' + v + '"'
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        return "[" + ", ".join(value(x) for x in v) + "]"

    lines = []
    for k, v in data.items():
        if not isinstance(v, (dict, list)) or (isinstance(v, list) and not all(isinstance(x, dict) for x in v)):
            lines.append(f"{k} = {value(v)}")
    for k, v in data.items():
        if isinstance(v, dict) and k != "materials":
            lines += [f"[{k}]"] + [f"{a} = {value(b)}" for a, b in v.items()]
    for name, m in data["materials"].items():
        lines += [f"[materials.{name}]"] + [f"{a} = {value(b)}" for a, b in m.items()]
    for entry in data["legs"]:
        lines += ["[[legs]]"] + [f"{a} = {value(b)}" for a, b in entry.items()]
    return "\n".join(lines) + "\n"
