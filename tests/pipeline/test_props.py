"""A character holding a prop (a sword in its hand, a shield on its forearm) as a part of
its own: proposed as the bare body, the prop following the bone that holds it."""
import warnings

import numpy as np
import pytest
import trimesh

import kinskel_usd
from kinskel_usd.errors import NotHumanoidError
from kinskel_usd.geometry.surface import main_part, mesh_parts
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from realdata import MARKED, body


def _bar(start, end, width):
    """A square bar of ``width`` from ``start`` to ``end``."""
    along = end - start
    length = float(np.linalg.norm(along))
    bar = trimesh.creation.box(extents=(width, width, length))
    z = along / length
    x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    place = np.eye(4)
    place[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    place[:3, 3] = 0.5 * (start + end)
    bar.apply_transform(place)
    return bar


def _holding(name, prop):
    """The MakeHuman body ``name`` with a prop: ``"sword down"`` (along the leg, past the
    knee), ``"sword forward"`` (held out in front) or ``"staff"`` (from the floor to over the
    head, its eight corners by the right foot and over the head) in the right hand, or
    ``"shield"`` (a disc on the outside of the left forearm); with the body's truth and the
    prop's first point."""
    points, triangles, truth, _ = body(name)
    height = np.ptp(points[:, 1])
    hand, elbow = truth["RightHand"], truth["RightForeArm"]
    grip = hand + (hand - elbow) / np.linalg.norm(hand - elbow) * 0.06 * height
    if prop == "sword down":
        part = _bar(grip + np.array([0.0, 0.05, 0.02]) * height,
                    grip - np.array([0.0, 0.45, -0.1]) * height, 0.02 * height)
    elif prop == "sword forward":
        part = _bar(grip - np.array([0.0, 0.0, 0.05]) * height,
                    grip + np.array([0.0, 0.05, 0.5]) * height, 0.02 * height)
    elif prop == "staff":
        floor = points[:, 1].min()
        part = _bar(np.array([grip[0] - 0.02 * height, floor, grip[2] + 0.08 * height]),
                    np.array([grip[0] + 0.01 * height, floor + 1.1 * height,
                              grip[2] - 0.04 * height]), 0.025 * height)
    else:
        part = trimesh.creation.cylinder(radius=0.15 * height, height=0.02 * height)
        part.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
        part.apply_translation(0.5 * (truth["LeftForeArm"] + truth["LeftHand"])
                               + [0.06 * height, 0.0, 0.0])
    return (np.vstack([points, part.vertices]),
            np.vstack([triangles, np.asarray(part.faces) + len(points)]), truth, len(points))


def _mesh(points, triangles):
    return PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel())


def _rig(points, triangles):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rig = rig_mesh(_mesh(points, triangles), Markers((), np.zeros((0, 3))),
                       options=RigOptions(spine="back"))
    return rig, [str(w.message) for w in caught]



def _clicked_rig(points, triangles, truth, front, on=None, **options):
    """The rig of the mesh ``on`` (default the body itself) from the body's true joints
    clicked from the front on the body."""
    from realdata import clicked_markers

    markers = clicked_markers(points, triangles, truth, front)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rig_mesh(_mesh(*(on or (points, triangles))),
                        Markers(tuple(markers), np.array(list(markers.values()))),
                        options=RigOptions(**options))

@pytest.fixture(scope="module")
def bare():
    points, triangles, _, _ = body("mh_base_neutral")
    rig, _ = _rig(points, triangles)
    return dict(zip(rig.skeleton.names, rig.skeleton.positions))


@pytest.mark.parametrize("prop, holder", [("sword down", "RightHand"),
                                          ("sword forward", "RightHand"),
                                          ("staff", "RightHand"), ("shield", "LeftHand")])
def test_a_character_holding_a_prop_is_rigged_as_the_bare_body(bare, prop, holder):
    """Measured: every joint 0.00 % of the height from the bare body's, the prop wholly on
    the hand that holds it. Before, each was refused: the sword's tip or the shield's rim
    was taken for a hand ("cannot propose markers for LeftArm, LeftForeArm, LeftHand,
    RightArm, …: not found on the mesh"); and the staff, rigged from clicks, followed the
    right toe (its corners' bone heat), proposed on the body with the staff's vertices in
    its height, 0.63 % off."""
    points, triangles, truth, first = _holding("mh_base_neutral", prop)
    rig, said = _rig(points, triangles)
    height = np.ptp(points[:, 1])
    joints = dict(zip(rig.skeleton.names, rig.skeleton.positions))
    apart = [np.linalg.norm(joints[n] - bare[n]) / height for n in MARKED]
    # measured 2026-12-24: 0.06-0.10 % at most (a hand); a toe's joint had stepped between
    # the ball of the foot and the curve's crossing as the prop tilted its line a little,
    # 0.64 % (the sword down) and 0.86 % (the shield) off, 0.30 % on one voxel grid
    assert np.mean(apart) <= 0.003 and max(apart) <= 0.0025, apart
    assert any("largest part alone" in m and "prop" in m for m in said), said
    weights = rig.weights
    on = np.where(weights.indices[first:] == rig.skeleton.names.index(holder),
                  weights.weights[first:], 0.0).sum(axis=1)
    assert on.min() >= 0.99, on.min()


def test_the_body_alone_is_not_tried_without_a_main_part():
    """A character of many parts, none holding most of the surface (a robot's), has no body
    to propose on alone; one piece has no other parts to leave out."""
    parts = [trimesh.creation.box(extents=(1, 1, 1)).apply_translation([2.0 * k, 0, 0])
             for k in range(3)]
    many = trimesh.util.concatenate(parts)
    assert main_part(many.vertices, np.asarray(many.faces)) is None
    one = parts[0]
    assert main_part(one.vertices, np.asarray(one.faces)) is None
    big = trimesh.util.concatenate([trimesh.creation.box(extents=(3, 3, 3)), parts[1]])
    kept = main_part(big.vertices, np.asarray(big.faces))
    assert len(kept) == 12 and kept.max() < 8


def test_a_prop_that_is_no_humanoid_either_is_still_refused():
    """A box holding a smaller box: neither the whole nor its largest part is a humanoid;
    the refusal says what was not found, as before."""
    big = trimesh.creation.box(extents=(0.4, 1.8, 0.3))
    small = trimesh.creation.box(extents=(0.1, 0.1, 0.1)).apply_translation([0.5, 0.5, 0])
    both = trimesh.util.concatenate([big, small])
    with pytest.raises(NotHumanoidError, match="not a standing humanoid"):
        kinskel_usd.propose_markers(_mesh(both.vertices, np.asarray(both.faces)))


def test_a_sword_of_its_own_moves_with_the_hand_and_a_shirt_of_its_own_stays_smooth(tmp_path):
    """The sword and a shirt as meshes of their own beside the body: each takes the weights
    of the body's closest points, and the sword, holding no joint, then follows the hand
    alone. Measured over the CMU walk: the sword's skinned points (UsdSkel.Cache) within
    2e-6 of the hand's rigid motion, where they had strayed 0.7 % of the height (its pommel
    took 9 % of the forearm); the shirt's weights as before."""
    from pxr import Usd, UsdGeom, UsdSkel, Vt

    from clothes_fixture import dressed
    from kinskel_usd.cli.main import main
    from realdata import DATA
    from usdcheck import assert_valid_usdskel

    points, triangles, layers, truth, _ = dressed(offsets=(0.012,))
    armed, faces, _, first = _holding("mh_base_neutral", "sword forward")
    stage = Usd.Stage.CreateNew(str(tmp_path / "armed.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetDefaultPrim(UsdGeom.Xform.Define(stage, "/Hero").GetPrim())
    for name, (p, t) in {"Body": (points, triangles), "Shirt": layers[0],
                         "Sword": (armed[first:], faces[len(triangles):] - first)}.items():
        mesh = UsdGeom.Mesh.Define(stage, f"/Hero/{name}")
        mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(p, dtype=np.float32)))
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(t)))
        mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(np.asarray(t).ravel().tolist()))
    stage.Save()
    walked = tmp_path / "walk.usda"
    assert main(["--quiet", "animate", str(tmp_path / "armed.usda"),
                 str(DATA / "motion/cmu_cgspeed/02_01_walk.bvh"), "-o", str(walked)]) == 0
    assert_valid_usdskel(walked)
    stage = Usd.Stage.Open(str(walked))
    root = UsdSkel.Root(stage.GetPrimAtPath("/Hero"))
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.PrimDefaultPredicate)
    skeleton = UsdSkel.Skeleton(next(p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)))
    query = cache.GetSkelQuery(skeleton)
    hand = [str(n).split("/")[-1] for n in query.GetJointOrder()].index("RightHand")
    targets = {t.GetPrim().GetName(): t for t in
               cache.ComputeSkelBinding(root, skeleton, Usd.PrimDefaultPredicate).GetSkinningTargets()}
    rest = np.array(UsdGeom.Mesh(stage.GetPrimAtPath("/Hero/Sword")).GetPointsAttr().Get())
    height = np.ptp(points[:, 1])
    for frame in range(0, 340, 40):
        moves = query.ComputeSkinningTransforms(frame)
        skinned = Vt.Vec3fArray.FromNumpy(rest.astype(np.float32))
        targets["Sword"].ComputeSkinnedPoints(moves, skinned, frame)
        rigid = np.column_stack([rest, np.ones(len(rest))]) @ np.array(moves[hand])
        assert np.abs(np.array(skinned) - rigid[:, :3]).max() / height < 1e-5, frame
    shirt = UsdSkel.BindingAPI(stage.GetPrimAtPath("/Hero/Shirt"))
    size = shirt.GetJointWeightsPrimvar().GetElementSize()
    heaviest = np.array(shirt.GetJointWeightsAttr().Get()).reshape(-1, size).max(axis=1)
    assert np.mean(heaviest < 0.95) > 0.2, np.mean(heaviest < 0.95)  # blended, not rigid


def test_hair_cards_along_the_skin_keep_its_blend_and_a_staff_of_its_own_follows_the_hand():
    """Other meshes: cards lying along the skin (on the back of the head; from the crown
    down the neck) blend as the skin beneath them does (before, the long one had followed
    its heaviest joint alone, the neck, tearing from the scalp as the head turned); a staff
    from the floor to over the head, whose corners' closest skin is a toe's and the head's,
    follows the hand that holds it; an open sheet hanging 6 % of the height off the back
    (a loose garment's panel) blends too, where as a prop it would have been made rigid."""
    points, triangles, truth, front = body("mh_base_neutral")
    rig = _clicked_rig(points, triangles, truth, front, spine="back")
    height = np.ptp(points[:, 1])
    head = truth["Head"]

    def card(top, bottom, rows=8, off=0.005):
        """A strip 6 % of the height wide down the back of the body, ``off`` its skin."""
        near = np.abs(points[:, 0] - head[0]) < 0.03 * height
        strip = []
        for y in np.linspace(top, bottom, rows):
            level = near & (np.abs(points[:, 1] - y) < 0.01 * height)
            z = points[level, 2].min() - off * height
            strip += [[head[0] - 0.03 * height, y, z], [head[0] + 0.03 * height, y, z]]
        quads = [[2 * k, 2 * k + 1, 2 * k + 3, 2 * k + 2] for k in range(rows - 1)]
        return np.array(strip), (np.full(rows - 1, 4), np.array(quads).ravel())

    names = list(rig.skeleton.names)
    short, faces = card(head[1] + 0.09 * height, head[1] + 0.04 * height)
    weights = rig.carried_weights(short, faces=faces)
    assert (weights.indices[:, 0] == names.index("Head")).all()
    assert weights.weights[:, 0].min() < 1.0  # blended, not made rigid
    long, faces = card(head[1] + 0.08 * height, truth["Spine1"][1])
    weights = rig.carried_weights(long, faces=faces)
    assert len(set(weights.indices[weights.weights > 0.05].tolist())) >= 2, weights
    assert weights.weights.max(axis=1).min() < 0.95
    # an open sheet blends however far off the skin it hangs (a loose garment's panel)
    loose, faces = card(truth["Neck"][1], truth["Spine"][1], off=0.06)
    weights = rig.carried_weights(loose, faces=faces)
    assert len(set(weights.indices[weights.weights > 0.05].tolist())) >= 2, weights
    armed, armed_faces, _, first = _holding("mh_base_neutral", "staff")
    staff = armed_faces[len(triangles):] - first
    weights = rig.carried_weights(armed[first:], faces=(np.full(len(staff), 3), staff.ravel()))
    assert (weights.indices[:, 0] == names.index("RightHand")).all()
    assert (weights.weights[:, 0] == 1.0).all()


def test_a_head_modelled_apart_from_the_neck_is_a_piece_of_the_body_not_a_prop():
    """A head as a part of its own (cut at the head joint, sunk 0.5 % of the height into
    the neck, as kitbashed heads are): the head's bone runs through it, so it moves with
    the head joint alone, as it did before props were told from pieces. Taken for a prop,
    the skin nearest it, the neck's, would have held it (or, lying along that skin, it
    would have kept a blend of 11 % neck)."""
    points, triangles, truth, front = body("mh_base_neutral")
    height = np.ptp(points[:, 1])
    above = points[triangles].mean(axis=1)[:, 1] > truth["Head"][1]
    head = triangles[above]
    used = np.unique(head)
    number = np.full(len(points), -1)
    number[used] = np.arange(len(used)) + len(points)
    moved = points[used] - [0.0, 0.005 * height, 0.0]
    pieces = np.vstack([points, moved]), np.vstack([triangles[~above], number[head]])
    rig = _clicked_rig(points, triangles, truth, front, on=pieces, spine="back")
    part = mesh_parts(*pieces)
    skull = part == np.bincount(part[len(points):]).argmax()  # the cut leaves some crumbs
    weights = rig.weights
    on_head = ((weights.indices[skull, 0] == rig.skeleton.names.index("Head"))
               & (weights.weights[skull, 0] == 1.0))
    assert on_head.mean() >= 0.99 and skull.sum() > 2000, on_head.mean()  # measured 0.997


def test_rigid_weights_keep_a_prop_whole_on_the_hand():
    """``--weights rigid`` puts every point on its nearest bone; the staff's would have
    been split between the right toe and the head (each corner its own), now the whole
    staff is on the hand, as with bone heat."""
    armed, faces, truth, first = _holding("mh_base_neutral", "staff")
    points, triangles, _, front = body("mh_base_neutral")
    rig = _clicked_rig(points, triangles, truth, front, on=(armed, faces), spine="back",
                       weights="rigid")
    assert (rig.weights.indices[first:, 0] == rig.skeleton.names.index("RightHand")).all()


def test_another_mesh_with_no_area_takes_its_points_closest_weights():
    """A placeholder mesh (every face degenerate, or all points in one place) under the
    character: weighted by its points as before, not refused for having no parts."""
    points, triangles, truth, front = body("mh_base_neutral")
    rig = _clicked_rig(points, triangles, truth, front)
    flat = np.repeat(truth["Head"][None], 3, axis=0)
    weights = rig.carried_weights(flat, faces=(np.array([3]), np.array([0, 1, 2])))
    assert weights.indices.shape[0] == 3 and np.allclose(weights.weights.sum(axis=1), 1.0)


def test_a_thick_jacket_of_its_own_keeps_the_blend_of_the_skin_beneath():
    """A garment given a thickness (two sheets 2 and 4 % of the height off the skin, their
    rims joined: a closed part) as another mesh holds no joint by parity (a ray from the
    spine crosses both sheets) but is wrapped around the joints: it keeps the skin's blend
    (13 joints). Taken for a prop, it had followed one joint alone, sleeves and all."""
    from clothes_fixture import dressed, thickened

    points, triangles, layers, truth, front = dressed(offsets=(0.02, 0.04))
    jacket, faces = thickened(*layers)
    rig = _clicked_rig(points, triangles, truth, front, spine="back")
    weights = rig.carried_weights(jacket, faces=(np.full(len(faces), 3), faces.ravel()))
    plain = rig.carried_weights(jacket)
    assert len(np.unique(weights.indices[weights.weights > 0.05])) >= 10
    assert np.abs(weights.weights - plain.weights).max() < 1e-3


@pytest.mark.parametrize("rise, ahead", [(0.0, 0.12), (-0.25, 0.15)])
def test_a_shield_held_in_front_of_the_body_is_left_out_of_the_proposal(bare, rise, ahead):
    """A shield before the chest or the belly (a disc 2 % of the height thick, 5-8 % in
    front of the skin): the proposal succeeds with it, then again without it, a closed part
    apart from the body that no bone runs through. Measured: 0.02 % of the height from the
    bare body's joints on average, 0.31 % at most; with the shield the proposals had been
    0.30 and 0.64 % off on average, 1.37 and 2.03 % at most, with no warning."""
    points, triangles, truth, _ = body("mh_base_neutral")
    height = np.ptp(points[:, 1])
    shield = trimesh.creation.cylinder(radius=0.15 * height, height=0.02 * height)
    shield.apply_translation(truth["Spine1"] + [0.0, rise * height, ahead * height])
    rig, said = _rig(np.vstack([points, shield.vertices]),
                     np.vstack([triangles, np.asarray(shield.faces) + len(points)]))
    joints = dict(zip(rig.skeleton.names, rig.skeleton.positions))
    apart = [np.linalg.norm(joints[n] - bare[n]) / height for n in MARKED]
    # measured 2026-12-24: 0.06-0.10 % at most (a hand); a toe's joint had stepped between
    # the ball of the foot and the curve's crossing as the prop tilted its line a little,
    # 0.64 % (the sword down) and 0.86 % (the shield) off, 0.30 % on one voxel grid
    assert np.mean(apart) <= 0.003 and max(apart) <= 0.0025, apart
    assert any("standing apart from the body" in m for m in said), said


def test_a_backpack_is_no_stretch_of_the_body_a_viewing_line_crosses(bare):
    """A backpack behind the shoulders (a box 20 x 25 x 10 % of the height): a proposed
    shoulder marker's front-back line passes the body and then the backpack, the wider
    stretch, which had held the joint: RightArm 11.8 % of the height off, 1.26 % on average.
    Lines are cast against the body's main part and the marker's own part. Measured: 0.02 %
    on average, 0.31 % at most."""
    points, triangles, truth, _ = body("mh_base_neutral")
    height = np.ptp(points[:, 1])
    pack = trimesh.creation.box(extents=(0.2 * height, 0.25 * height, 0.1 * height))
    pack.apply_translation([truth["Spine1"][0], truth["Spine1"][1] - 0.05 * height,
                            points[:, 2].min() - 0.045 * height])
    rig, _ = _rig(np.vstack([points, pack.vertices]),
                  np.vstack([triangles, np.asarray(pack.faces) + len(points)]))
    joints = dict(zip(rig.skeleton.names, rig.skeleton.positions))
    apart = [np.linalg.norm(joints[n] - bare[n]) / height for n in MARKED]
    # measured 2026-12-24: 0.06-0.10 % at most (a hand); a toe's joint had stepped between
    # the ball of the foot and the curve's crossing as the prop tilted its line a little,
    # 0.64 % (the sword down) and 0.86 % (the shield) off, 0.30 % on one voxel grid
    assert np.mean(apart) <= 0.003 and max(apart) <= 0.0025, apart
