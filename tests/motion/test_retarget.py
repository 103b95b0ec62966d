"""Retargeting CMU and MakeHuman motion onto a skeleton rigged from a MakeHuman body."""
import json

import numpy as np
import pytest
from pxr import Usd, UsdSkel

import kinskel_usd
from kinskel_usd.model import Skeleton
from kinskel_usd.motion.bvh import read_bvh, world_transforms
from kinskel_usd.motion.joint_map import automatic_joint_map
from kinskel_usd.motion.retarget import retarget, up_axis_of
from motion_figures import segment_angles
from kinskel_usd.usd.convert import matrix_from_usd
from realdata import DATA, import_makehuman_asset, need_data
from usdcheck import assert_valid_usdskel

MOTION = DATA / "motion"
CLIPS = ["cmu_cgspeed/02_01_walk.bvh", "cmu_cgspeed/05_06_modern_dance.bvh",
         "cmu_cgspeed/01_01_forward_jumps.bvh", "cmu_3dsmax/131_01_start_walk_stop.bvh",
         "makehuman/walk1.bvh"]
LIMBS = [(f"{s}{a}", f"{s}{b}") for s in ("Left", "Right")
         for a, b in (("UpLeg", "Leg"), ("Leg", "Foot"), ("Arm", "ForeArm"), ("ForeArm", "Hand"))]


@pytest.fixture(scope="module")
def rigged(tmp_path_factory):
    need_data()
    folder = tmp_path_factory.mktemp("retarget")
    asset, _ = import_makehuman_asset(folder)
    kinskel_usd.rig_file(asset, folder / "rigged.usda")
    return folder, folder / "rigged.usda"


@pytest.fixture(scope="module", params=CLIPS)
def retargeted(request, rigged):
    folder, rig = rigged
    output = folder / (request.param.replace("/", "_") + ".usda")
    report = kinskel_usd.retarget_file(rig, MOTION / request.param, output).report
    return request.param, rig, output, report


def _joint_world(path):
    """UsdSkel's joint transforms (skeleton space) at every time code, (f, k, 4, 4)."""
    stage = Usd.Stage.Open(str(path))
    skel_prim = next(p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton))
    cache = UsdSkel.Cache()
    query = cache.GetSkelQuery(UsdSkel.Skeleton(skel_prim))
    names = [j.split("/")[-1] for j in UsdSkel.Skeleton(skel_prim).GetJointsAttr().Get()]
    start, end = int(stage.GetStartTimeCode()), int(stage.GetEndTimeCode())
    world = np.array([[matrix_from_usd(m) for m in query.ComputeJointSkelTransforms(t)]
                      for t in range(start, end + 1)])
    return stage, names, world


def test_output_passes_the_checks_and_plays_at_the_clip_rate(retargeted):
    clip, _, output, report = retargeted
    assert_valid_usdskel(output)
    stage = Usd.Stage.Open(str(output))
    motion = read_bvh(MOTION / clip)
    assert stage.GetTimeCodesPerSecond() == pytest.approx(motion.fps)
    assert stage.GetFramesPerSecond() == pytest.approx(motion.fps)
    assert stage.GetEndTimeCode() - stage.GetStartTimeCode() + 1 == report["frames"]
    assert report["frames"] == motion.frames - (1 if report["reference_dropped"] else 0)
    anim = next(p for p in stage.Traverse() if p.IsA(UsdSkel.Animation))
    rotations = UsdSkel.Animation(anim).GetRotationsAttr()
    times = rotations.GetTimeSamples()
    quats = np.array([np.array(rotations.Get(t)) for t in times[:200]])  # x, y, z, w
    assert (np.einsum("fkq,fkq->fk", quats[1:], quats[:-1]) >= 0).all()  # continuous signs
    assert len(UsdSkel.Animation(anim).GetJointsAttr().Get()) == 19


def test_limb_bones_follow_the_mapped_source_segments(retargeted):
    clip, _, output, report = retargeted
    stage, names, world = _joint_world(output)
    motion = read_bvh(MOTION / clip)
    source = world_transforms(motion)[report["source_frames_used"][0]:report["source_frames_used"][1]]
    angles = segment_angles(world, names, source, motion.names, report["map"], report["source_up"],
                            LIMBS)
    assert angles.mean() <= 2.0 and np.percentile(angles, 95) <= 6.0, (angles.mean(), np.percentile(angles, 95))


def test_usdskel_joint_transforms_equal_our_forward_kinematics(retargeted, rigged):
    clip, rig, output, report = retargeted
    stage, names, world = _joint_world(output)
    from kinskel_usd.usd.read import find_skeleton, read_skeleton

    rig_stage = Usd.Stage.Open(str(rig))
    skeleton = read_skeleton(find_skeleton(rig_stage))
    ours = retarget(read_bvh(MOTION / clip), skeleton)
    height = np.ptp(skeleton.positions[:, 1])
    assert np.abs(world[:, :, :3, 3] - ours.world[:, :, :3, 3]).max() <= 1e-5 * height
    assert np.abs(world[:, :, :3, :3] - ours.world[:, :, :3, :3]).max() <= 1e-5


def test_root_travels_as_far_for_its_size(retargeted, rigged):
    clip, rig, output, report = retargeted
    stage, names, world = _joint_world(output)
    motion = read_bvh(MOTION / clip)
    source = world_transforms(motion)[report["source_frames_used"][0]:report["source_frames_used"][1]]
    up_source = np.array(report["source_up"])
    root = motion.names.index(report["map"]["Hips"])

    def path_over_height(points, up, lowest):
        flat = points - np.outer(points @ up, up)
        return np.linalg.norm(np.diff(flat, axis=0), axis=1).sum() / (points[0] @ up - lowest)

    source_ratio = path_over_height(source[:, root, :3, 3], up_source,
                                    (source[0, :, :3, 3] @ up_source).min())
    target_ratio = path_over_height(world[:, names.index("Hips"), :3, 3], np.array([0, 1.0, 0]),
                                    world[0, :, 1, 3].min())
    assert target_ratio == pytest.approx(source_ratio, rel=0.10)


def test_feet_in_contact_do_not_skate_or_sink(retargeted):
    from kinskel_usd.motion.foot_contacts import skate_ratio

    clip, _, output, report = retargeted
    stage, names, world = _joint_world(output)
    motion = read_bvh(MOTION / clip)
    source = world_transforms(motion)[report["source_frames_used"][0]:report["source_frames_used"][1]]
    up_source = np.array(report["source_up"])
    source_height = np.ptp(source[0, :, :3, 3] @ up_source)
    height = np.ptp(world[0, :, 1, 3])
    for side in ("Left", "Right"):
        ours = world[:, names.index(f"{side}Foot"), :3, 3]
        theirs = source[:, motion.names.index(report["map"][f"{side}Foot"]), :3, 3]
        assert skate_ratio(ours, np.array([0, 1.0, 0]), motion.fps, height) <= \
            skate_ratio(theirs, up_source, motion.fps, source_height) + 0.02
        for joint in (f"{side}Foot", f"{side}ToeBase"):
            track = world[:, names.index(joint), 1, 3]
            assert track.min() >= np.percentile(track, 5) - 0.01 * height


def test_report_lists_the_map_and_unmapped_joints(retargeted):
    clip, _, _, report = retargeted
    assert len(report["map"]) == 19 and report["unmapped_target"] == []
    if "3dsmax" in clip:
        assert report["map"]["LeftArm"] == "LeftShoulder" and report["map"]["LeftUpLeg"] == "LeftHip"
        assert "LeftCollar" in report["unmapped_source"]
    if "makehuman" in clip:
        assert report["map"]["LeftForeArm"] == "LoArm_L" and report["source_up"] == [0.0, 0.0, 1.0]


def test_self_retarget_reproduces_the_source():
    need_data()
    motion = read_bvh(MOTION / "cmu_cgspeed/05_06_modern_dance.bvh")
    rest = world_transforms(motion, slice(0, 1))[0]
    skeleton = Skeleton(motion.names, motion.parents, rest)
    moved = retarget(motion, skeleton, keep_reference=True, foot_fix=False)
    assert moved.joint_map.pairs == {n: n for n in motion.names}
    source = world_transforms(motion)[:, :, :3, 3]
    height = np.ptp(source[0] @ up_axis_of(source[0], motion.parents, motion.names))
    assert np.abs(moved.world[:, :, :3, 3] - source).max() <= 1e-4 * height


def test_retarget_never_modifies_its_inputs(rigged, tmp_path):
    import hashlib

    folder, rig = rigged
    clip = MOTION / "makehuman/walk1.bvh"
    before = [hashlib.sha256(p.read_bytes()).hexdigest() for p in (rig, clip)]
    kinskel_usd.retarget_file(rig, clip, tmp_path / "w.usda")
    assert [hashlib.sha256(p.read_bytes()).hexdigest() for p in (rig, clip)] == before
    with pytest.raises(kinskel_usd.BadInputError, match="output is the input"):
        kinskel_usd.retarget_file(rig, clip, rig)


def test_in_place_keeps_the_root_over_its_start(rigged, tmp_path):
    folder, rig = rigged
    kinskel_usd.retarget_file(rig, MOTION / "cmu_cgspeed/02_01_walk.bvh", tmp_path / "walk.usda",
                              in_place=True)
    _, names, world = _joint_world(tmp_path / "walk.usda")
    hips = world[:, names.index("Hips"), :3, 3]
    height = np.ptp(world[0, :, 1, 3])
    assert np.abs(hips[:, [0, 2]] - hips[0, [0, 2]]).max() < 1e-6 * height
    assert np.ptp(hips[:, 1]) > 0  # it still bobs up and down


def test_fps_override_and_joint_map_file(rigged, tmp_path):
    folder, rig = rigged
    mapping = tmp_path / "map.json"
    motion = read_bvh(MOTION / "cmu_cgspeed/02_01_walk.bvh")
    auto = automatic_joint_map(motion.names, motion.parents,
                               world_transforms(motion, slice(0, 1))[0, :, :3, 3],
                               ["Hips", "LeftUpLeg"], np.array([-1, 0]))
    assert auto.pairs == {"Hips": "Hips", "LeftUpLeg": "LeftUpLeg"}
    mapping.write_text(json.dumps({"Hips": "Hips", "LeftLeg": "LeftLeg"}))
    report = kinskel_usd.retarget_file(rig, MOTION / "cmu_cgspeed/02_01_walk.bvh",
                                       tmp_path / "out.usda", joint_map=mapping, fps=60).report
    assert report["map"] == {"Hips": "Hips", "LeftLeg": "LeftLeg"} and report["fps"] == 60
    assert "RightLeg" in report["unmapped_target"]
    assert Usd.Stage.Open(str(tmp_path / "out.usda")).GetTimeCodesPerSecond() == 60


def test_spine_and_neck_follow_the_source_chains(retargeted):
    """Chains of other joint counts (CMU's LowerBack, Spine, Spine1 onto Spine, Spine1; the
    MakeHuman BVH's Spine1-3): the target's spine and neck bend as the source's. Measured
    on the chord from the pelvis to the neck and from the chest to the head: 0.1-4.1 degrees
    on the walks, up to 10 on the dance (its lower back bends where the target has no joint);
    without following the chains the MakeHuman walk was 12 degrees off."""
    clip, _, output, report = retargeted
    stage, names, world = _joint_world(output)
    motion = read_bvh(MOTION / clip)
    source = world_transforms(motion)[report["source_frames_used"][0]:report["source_frames_used"][1]]
    for a, b in (("Hips", "Neck"), ("Spine1", "Head")):
        angles = segment_angles(world, names, source, motion.names, report["map"],
                                report["source_up"], [(a, b)])
        bound = 5.0 if "walk" in clip else 11.0
        assert angles.mean() <= bound, (a, b)


def test_an_animation_that_fails_its_own_checks_is_not_written(rigged, tmp_path, monkeypatch):
    """A defect in what the retarget authored (here injected: rotations for one joint fewer
    than the skeleton has) stops it before the file is written."""
    from pxr import Vt

    from kinskel_usd.errors import KinskelError
    from kinskel_usd.usd import write

    _, rig = rigged
    authored = write.write_animation

    def broken(stage, skeleton_prim, local, times, **options):
        path = authored(stage, skeleton_prim, local, times, **options)
        rotations = UsdSkel.Animation(stage.GetPrimAtPath(path)).GetRotationsAttr()
        rotations.Set(Vt.QuatfArray(list(rotations.Get(times[0]))[:-1]), times[0])
        return path

    monkeypatch.setattr(write, "write_animation", broken)
    with pytest.raises(KinskelError, match="the animation as authored fails its own checks "
                                           ".*rotations.*nothing was written"):
        kinskel_usd.retarget_file(rig, MOTION / CLIPS[0], tmp_path / "moved.usda")
    assert not (tmp_path / "moved.usda").exists()
