"""The right tree and joints on characters unlike the MakeHuman bodies: a T-posed body with
eyes and brows as separate parts, a robot of 65 parts, a mannequin of separate segments,
a T-posed body in a skirt. Markers are clicked from the front on the true joints."""
import warnings

import numpy as np
import pytest

from kinskel_usd.errors import ImplausibleRigError
from kinskel_usd.geometry.clicking import markers_seen_from
from kinskel_usd.geometry.sample_characters import make_segmented_mannequin, make_skirted_humanoid
from kinskel_usd.geometry.surface import triangulate
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.pipeline.rig import rig_mesh
from kinskel_usd.sample import SAMPLE_MARKERS, marked_body
from realdata import CMU_PARENTS, LIMBS, TRUNK, body, character

FRONT = np.array([0.0, 0.0, 1.0])


def _rigged(points, counts, indices, truth, names=None):
    """``(result, back, caught)``: the rig from the true joints clicked from the front,
    named ``names`` (default their own), each given name's own, and what was warned."""
    triangles, _ = triangulate(counts, indices)
    clicked = markers_seen_from(FRONT, points, triangles, truth)
    given = list(names or clicked)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = rig_mesh(PolygonMesh(points, counts, indices, name="character"),
                          Markers(tuple(given), np.array(list(clicked.values()))),
                          options=None)
    return result, dict(zip(given, clicked)), caught


def _rig(points, counts, indices, truth, names=None):
    result, back, caught = _rigged(points, counts, indices, truth, names)
    height = np.ptp(points[:, 1])
    placed = {back[n]: p for n, p in zip(result.marker_names, result.skeleton.positions)}
    error = {n: 100 * np.linalg.norm(placed[n] - truth[n]) / height for n in truth}
    parents = {back[result.marker_names[j]]: (back[result.marker_names[p]] if p >= 0 else None)
               for j, p in enumerate(result.skeleton.parents)}
    return parents, error, [str(w.message) for w in caught]


GENERATED = {"mannequin": make_segmented_mannequin, "skirt": make_skirted_humanoid}


def _subject(which):
    """``(points, face counts, face indices, true joints)`` of a character by name: a
    generated one, a MakeHuman body or a character from another source."""
    if which in GENERATED:
        made = GENERATED[which]()
        return made.points, made.face_counts, made.face_indices, {
            n: made.joints[n] for n in SAMPLE_MARKERS}
    if which.startswith("mh_"):
        points, triangles, joints, _ = body(which)
        truth = {n: joints[n] for n in SAMPLE_MARKERS}
    else:
        points, triangles, truth = character(which)
    return points, np.full(len(triangles), 3), triangles.ravel(), truth


@pytest.mark.parametrize("name", ["quaternius_male", "robot_expressive"])
def test_characters_from_other_sources_get_the_cmu_tree_and_their_limb_joints(name):
    *mesh, truth = _subject(name)
    parents, error, caught = _rig(*mesh, truth)
    assert parents == {n: CMU_PARENTS[n] for n in truth}
    limbs = [error[n] for n in truth if n in LIMBS]
    assert np.mean(limbs) <= 1.5 and max(limbs) <= 4.0, error
    assert not [w for w in caught if "linked" in w or "hangs from" in w], caught


@pytest.mark.parametrize("which", sorted(GENERATED))
def test_generated_mannequin_and_skirt_get_the_cmu_tree(which):
    *mesh, truth = _subject(which)
    parents, error, caught = _rig(*mesh, truth)
    assert parents == CMU_PARENTS
    limbs = [error[n] for n in LIMBS]
    # measured 2026-12-22: mannequin 0.22 % mean, 0.63 % worst (a toe; a shoulder was
    # 1.11 % before a segment's root went to the gap at its end); skirt 0.10 %, 0.35 % (its
    # ankles, on heel-less feet, were 1.56 % before they went under the shin)
    assert np.mean(limbs) <= 0.5 and max(limbs) <= 1.0, error
    # the generated trunk joints are centred, as kinskel's default spine puts them:
    # measured 0.94 % worst (the mannequin's neck, in the gap under its head; 1.09 % in
    # the middle of the section there), 0.44 %; 2.36 % with the spine in the back
    assert max(error[n] for n in TRUNK) <= 1.0, error
    if which == "mannequin":  # knees, elbows, wrists and toes sit in gaps between segments
        in_gaps = [side + joint for side in ("Left", "Right")
                   for joint in ("Leg", "ForeArm", "Hand", "ToeBase")]
        assert max(error[n] for n in in_gaps) <= 0.7, error


@pytest.mark.parametrize("variant", [{"arm_angle": 0.0}, {"cell": 0.01}, {"gap": 0.012}])
def test_every_joint_of_other_mannequins_within_one_percent(variant):
    # T-posed (the elbow's end faces look sideways), finer, a narrower gap: measured
    # 2026-12-22 worst 0.94, 0.91, 0.88 % (the neck); before, the T-pose's elbows were
    # 3.4 % off and a shoulder of the other two 9.0 and 8.7 %
    made = make_segmented_mannequin(**variant)
    truth = {n: made.joints[n] for n in SAMPLE_MARKERS}
    parents, error, _ = _rig(made.points, made.face_counts, made.face_indices, truth)
    assert parents == CMU_PARENTS
    assert max(error.values()) <= 1.0, error


def test_segmented_mannequin_parts_are_closed_and_apart():
    from kinskel_usd.geometry.surface import is_closed, mesh_parts

    made = make_segmented_mannequin()
    triangles, _ = triangulate(made.face_counts, made.face_indices)
    parts = mesh_parts(made.points, triangles)
    assert parts.max() + 1 == 16 and is_closed(triangles)
    # the knee lies in the gap: no part contains it within a centimetre
    knee = made.joints["LeftLeg"]
    assert np.linalg.norm(made.points - knee, axis=1).min() > 0.005


def test_markers_named_the_wrong_way_round_are_warned_about():
    *mesh, truth = _subject("quaternius_male")
    names = [("RightHand" if n == "LeftHand" else "LeftHand" if n == "RightHand" else n)
             for n in truth]
    # the hands swapped: the names give a tree, and the geometry says where it is wrong
    parents, error, caught = _rig(*mesh, truth, names)
    said = [w for w in caught if "linked by their names" in w]
    assert len(said) == 2 and all("Hand" in w and "ForeArm" in w for w in said), caught


def _renamed(truth):
    return [f"j{k + 1:02d}" for k in range(len(truth))]


@pytest.mark.parametrize("which", ["quaternius_male", "skirt", "mh_base_neutral"])
def test_markers_with_unknown_names_still_get_the_humanoid_tree(which):
    *mesh, truth = _subject(which)
    parents, error, caught = _rig(*mesh, truth, _renamed(truth))
    assert parents == CMU_PARENTS


@pytest.mark.parametrize("which", ["quaternius_male", "skirt", "mh_base_neutral"])
def test_unnamed_markers_get_the_joint_frames_named_ones_do(which):
    """The tree guesses unnamed markers' sides along a front-back axis of either sign; the
    toes of the roles it gives them say which way the body faces, so every joint's frame
    has its +Z to the front as the named rig's has (the skirt's and the MakeHuman body's
    had pointed backwards; the joints themselves are placed without roles, a little apart)."""
    *mesh, truth = _subject(which)
    frames = []
    for names in (None, _renamed(truth)):
        result, back, _ = _rigged(*mesh, truth, names)
        frames.append({back[n]: m for n, m in zip(result.marker_names,
                                                   result.skeleton.bind_transforms)})
    fronts = {n: float(frames[0][n][:3, 2] @ frames[1][n][:3, 2]) for n in truth}
    assert min(fronts.values()) > 0.9, fronts


@pytest.mark.parametrize("which", ["quaternius_male", "skirt", "mh_base_neutral"])
@pytest.mark.parametrize("unknown", [{"Hips": "Hüfte", "LeftLeg": "Knie.L"},
                                     {"Spine1": "chest_C", "RightForeArm": "elbow_R",
                                      "LeftToeBase": "zeh_l"}])
def test_a_few_names_kinskel_does_not_know_among_known_ones_take_their_places(which, unknown):
    """Among standard names, the markers with names kinskel does not know take the roles
    the body gives them where that puts every named marker where its name does. The
    MakeHuman base with its hips called "Hüfte" and its left knee "Knie.L" had been rigged
    from its spine, the hips hung from the left thigh and the knee from the foot, with a
    warning only."""
    *mesh, truth = _subject(which)
    names = [unknown.get(n, n) for n in truth]
    parents, error, caught = _rig(*mesh, truth, names)
    assert parents == CMU_PARENTS, parents


def test_an_extra_marker_with_a_name_kinskel_does_not_know_still_hangs_by_contact():
    """A twentieth marker (a tail under the hips' back) does not fit a humanoid's joints:
    the named ones keep their tree and the tail, on the midline, hangs from the trunk joint
    its cluster touches (it had hung from the right thigh, which its cluster touches too)."""
    *mesh, truth = _subject("mh_base_neutral")
    points = mesh[0]
    height = np.ptp(points[:, 1])
    behind = points[np.abs(points[:, 1] - (truth["Hips"][1] - 0.03 * height)) < 0.01 * height]
    tail = behind[np.argmin(behind[:, 2])] + [0.0, 0.0, 0.01 * height]
    result, back, _ = _rigged(*mesh, truth)
    clicked = markers_seen_from(FRONT, points, triangulate(*mesh[1:])[0], truth)
    given = Markers(tuple(clicked) + ("Tail",), np.vstack([np.array(list(clicked.values())), tail]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = rig_mesh(PolygonMesh(*mesh, name="character"), given)
    names = result.marker_names
    parents = {names[j]: (names[p] if p >= 0 else None) for j, p in enumerate(result.skeleton.parents)}
    assert {n: parents[n] for n in CMU_PARENTS} == CMU_PARENTS
    assert parents["Tail"] in ("Hips", "Spine"), parents["Tail"]  # it had hung from a thigh


@pytest.mark.parametrize("which", ["robot_expressive", "mannequin"])
def test_unknown_names_on_separate_parts_are_an_error_naming_the_joints(which):
    *mesh, truth = _subject(which)
    with pytest.raises(ImplausibleRigError, match=r"could not be placed in a humanoid tree") as caught:
        _rig(*mesh, truth, _renamed(truth))
    assert "'j" in str(caught.value)


def test_each_rigid_segment_follows_one_bone_and_the_torso_bends():
    from kinskel_usd.geometry.surface import mesh_parts

    mesh, markers, _ = marked_body(make_segmented_mannequin(), "mannequin")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = rig_mesh(mesh, markers)
    triangles, _ = triangulate(mesh.face_counts, mesh.face_indices)
    parts = mesh_parts(mesh.points, triangles)
    drivers = []
    for part in range(parts.max() + 1):
        w, i = result.weights.weights[parts == part], result.weights.indices[parts == part]
        drivers.append({result.skeleton.names[j] for j in np.unique(i[w > 0.01])})
    torso = int(np.argmax(np.bincount(parts)))
    assert len(drivers[torso]) >= 3  # it holds the hips and the spine: smooth
    single = [d for k, d in enumerate(drivers) if k != torso and len(d) == 1]
    # upper arms, forearms, hands, thighs, shins, feet: one bone each (toes may span theirs)
    assert len(single) >= 12, drivers


def test_an_unnamed_marker_on_the_midline_hangs_from_the_trunk_not_a_limb(monkeypatch):
    """Where the body cannot give the unnamed markers roles (here made to decline), the
    tree hangs them by contact, and one on the midline ("Hüfte") from a trunk joint: it had
    hung from the left thigh, the body's hips following the left leg."""
    import kinskel_usd.pipeline.rig as rig_module

    monkeypatch.setattr(rig_module, "unnamed_roles", lambda roles, *rest: roles)
    *mesh, truth = _subject("mh_base_neutral")
    names = [{"Hips": "Hüfte", "LeftLeg": "Knie.L"}.get(n, n) for n in truth]
    result, back, _ = _rigged(*mesh, truth, names)
    given = result.marker_names
    parents = {given[j]: (given[p] if p >= 0 else None) for j, p in enumerate(result.skeleton.parents)}
    assert parents["Hüfte"] in ("Spine", "Spine1"), parents
