"""The FEA backends on legs of several segments and section kinds (issue 25, milestone 2):
the mesh's sections and orientations, OpenSees and CalculiX against the models on
``hou-6pss-leaf``."""

import numpy as np
import pytest

import elastokin as ek
from elastokin.fea.mesh import build_mesh, segment_kinds
from elastokin.sections import RectangleSection

from .test_segments import BRONZE, DURAL, leaf, segmented


@pytest.fixture(scope="module")
def leafy():
    return ek.load_platform("hou-6pss-leaf")


def test_leaf_platform_is_the_round_one_with_crossed_leaves(leafy):
    """Two crossed leaves per joint whose soft bending compliance per joint equals the ⌀1 mm
    wire's within 1.1 % (6.5 mm / I1 against 13 mm / I_wire), the rest of hou-6pss unchanged."""
    hou = ek.load_platform()
    assert leafy.home == hou.home and np.array_equal(leafy.base_joints, hou.base_joints)
    for i, leg in enumerate(leafy.legs):
        lower, upper = leg.segments[:2], leg.segments[3:]
        assert [s.name for s in leg.segments] == ["lower leaf 1", "lower leaf 2", "rod", "upper leaf 1", "upper leaf 2"]
        a = leafy.leg_axes[i]
        for pair in (lower, upper):
            w = [s.principal_frame(a)[:, 0] for s in pair]
            assert abs(w[0] @ w[1]) < 1e-6  # crossed: the width directions at right angles
            sec = pair[0].section
            wire = np.pi / 64
            assert (6.5 / sec.i1) / (13.0 / wire) == pytest.approx(1.0, abs=0.011)
        assert leg.segments[2] == hou.legs[i].rod


def test_mesh_sections_orientations_and_kinds(leafy):
    mesh = build_mesh(leafy)
    assert segment_kinds(leafy.legs[0]) == ["lower_flexure", "flexure", "rod", "flexure", "upper_flexure"]
    for grp in mesh.groups:
        if isinstance(grp.section, RectangleSection):
            seg = next(s for s in leafy.legs[grp.leg].segments if s.section is grp.section)
            np.testing.assert_allclose(grp.orientation, seg.principal_frame(leafy.leg_axes[grp.leg])[:, 0], atol=1e-15)
    # the built-in round platform keeps its groups: names, kinds, orientations
    hou = build_mesh(ek.load_platform())
    assert [g.name for g in hou.groups[:5]] == ["L1_LOWER_FLEXURE", "L1_ROD", "L1_UPPER_FLEXURE", "L1_SPOKE", "L1_STUB"]
    assert hou.groups[0].diameter == 1.0 and hou.groups[1].diameter == 10.0
    # a middle flexible segment is meshed like the flexures (graded, flexure_elements)
    n = mesh.spec.flexure_elements
    assert len(mesh.groups_of(0)[1].elements) == n and len(mesh.groups_of(0)[2].elements) == mesh.spec.rod_elements


def test_calculix_builds_a_leaf_as_rect_and_refuses_the_plate_modulus(leafy):
    """CalculiX: a leaf is ``SECTION=RECT`` (width along local 1, the width direction on the next
    line, then the thickness); a leaf with ``plate = true`` is refused in one sentence (one
    modulus per material in the expanded bricks)."""
    from elastokin.fea.calculix import write_deck

    deck = write_deck(leafy, build_mesh(leafy), "inverse", np.zeros((1, 6)), nlgeom=False)
    text = deck if isinstance(deck, str) else deck[0]
    lines = text[text.index("ELSET=L1_LOWER_FLEXURE, MATERIAL") :].splitlines()
    assert lines[0].endswith("SECTION=RECT") and [float(x) for x in lines[1].split(",")] == [2.0, 0.53]
    w = leafy.legs[0].segments[0].principal_frame(leafy.leg_axes[0])[:, 0]
    np.testing.assert_allclose([float(x) for x in lines[2].split(",")], w, atol=1e-12)
    plate = ek.platform_from_dict(
        segmented([leaf(13.0, plate=True), {"length": 74.0, "diameter": 10.0, "material": DURAL}, leaf(13.0)])
    )
    with pytest.raises(ek.ConfigError, match="does not build a leaf's plate modulus .* plate = false") as info:
        write_deck(plate, build_mesh(plate), "inverse", np.zeros((1, 6)), nlgeom=False)
    assert "\n" not in str(info.value)


def test_calculix_deck_of_a_tube_is_a_pipe_of_its_wall():
    from elastokin.fea.calculix import write_deck

    tube = {"length": 74.0, "diameter": 10.0, "bore": 8.0, "material": DURAL}
    flex = {"length": 13.0, "diameter": 1.0, "material": BRONZE}
    p = ek.platform_from_dict(segmented([flex, tube, flex]))
    deck = write_deck(p, build_mesh(p), "inverse", np.zeros((1, 6)), nlgeom=False)
    text = deck if isinstance(deck, str) else deck[0]
    rod = text[text.index("ELSET=L1_ROD, MATERIAL") :].splitlines()
    assert [float(x) for x in rod[1].split(",")] == [5.0, 1.0]  # outer radius, wall
    solid = text[text.index("ELSET=L1_LOWER_FLEXURE, MATERIAL") :].splitlines()
    assert [float(x) for x in solid[1].split(",")] == [0.5, 0.5]  # a solid circle: wall = radius


@pytest.mark.fea
def test_linear_opensees_matches_the_linear_model_on_the_leaf_platform(leafy):
    """Both bending axes, their orientation (vecxz = the width direction) and the series J in the
    beam elements: linear OpenSees against ``LinearModel(c_s = ∞)`` to 0.01 µm (measured
    4.4e-5 µm: the two are the same beam theory, the difference is round-off and the stiff
    spokes)."""
    pytest.importorskip("openseespy")
    poses = np.array([[0.5, -0.3, 0.2, 0.1, -0.2, 0.15], [0.0, 0.0, 0.3, 0.0, 0.0, 0.0]])
    fea = ek.fea.inverse(leafy, poses, solver="opensees", nlgeom=False)
    lin = ek.LinearModel(leafy, actuator_compliance=float("inf")).inverse(poses)
    assert np.abs(fea.actuators - lin).max() <= 0.01e-3


@pytest.mark.fea
def test_large_deflection_forward_matches_opensees_on_the_leaf_platform(leafy):
    """Corotational OpenSees (default mesh) forward at the rod model's equilibrium-IK inputs of
    (0, 0, 0, 3°, 3°, 3°): within 0.05 µm and 1 µrad (measured 0.013 µm, 0.35 µrad; all three
    issue poses in docs/leaf-platform.md), and each joint's peak von Mises stress (the
    rectangle's σ = N/A + |M1|/W1 + |M2|/W2, τ = T/(α w t²) on the width direction, over both
    leaves) within 1 % of the peak (measured 0.011 %)."""
    pytest.importorskip("openseespy")
    pose = np.array([0.0, 0.0, 0.0, 3.0, 3.0, 3.0])
    s = ek.NonlinearModel(leafy).inverse(pose)
    fk = ek.fea.forward(leafy, s, solver="opensees", stresses=True)
    res = ek.NonlinearModel(leafy).solve_forward(s)
    q = res.poses
    assert np.abs(fk.poses[:3] - q[:3]).max() < 0.05e-3
    assert np.radians(np.abs(fk.poses[3:] - q[3:]).max()) < 1e-6
    ours = res.extras["flexure_stress"].reshape(6, 2)
    assert np.abs(np.asarray(fk.max_von_mises).reshape(6, 2) - ours).max() <= 0.01 * ours.max()
