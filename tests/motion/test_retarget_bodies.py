"""Every clip onto skeletons rigged from each MakeHuman body (core only, no files)."""
import numpy as np
import pytest

from kinskel_usd.motion.bvh import read_bvh, world_transforms
from kinskel_usd.motion.foot_contacts import skate_ratio
from kinskel_usd.motion.retarget import retarget
from motion_figures import segment_angles
from realdata import DATA, makehuman_skeleton

BODIES = ["mh_base_neutral", "mh_male_young_average", "mh_female_young_average",
          "mh_female_young_athletic"]
CLIPS = ["cmu_cgspeed/02_01_walk.bvh", "cmu_cgspeed/05_06_modern_dance.bvh",
         "cmu_cgspeed/01_01_forward_jumps.bvh", "cmu_3dsmax/131_01_start_walk_stop.bvh",
         "makehuman/walk1.bvh"]
LIMBS = [(f"{s}{a}", f"{s}{b}") for s in ("Left", "Right")
         for a, b in (("UpLeg", "Leg"), ("Leg", "Foot"), ("Arm", "ForeArm"), ("ForeArm", "Hand"))]


@pytest.fixture(scope="module", params=BODIES)
def skeleton(request):
    return makehuman_skeleton(request.param)


@pytest.mark.parametrize("clip", CLIPS)
def test_limbs_feet_and_floor(skeleton, clip):
    motion = read_bvh(DATA / "motion" / clip)
    moved = retarget(motion, skeleton)
    source = world_transforms(motion)[moved.source_frames]
    source_up = np.array(moved.report["source_up"])
    names, index = list(skeleton.names), {n: i for i, n in enumerate(motion.names)}
    angles = segment_angles(moved.world, names, source, motion.names, moved.joint_map.pairs,
                            source_up, LIMBS)
    assert angles.mean() <= 2.0 and np.percentile(angles, 95) <= 6.0
    height = np.ptp(skeleton.positions[:, 1])
    source_height = np.ptp(source[0, :, :3, 3] @ source_up)
    for side in ("Left", "Right"):
        foot = moved.world[:, names.index(f"{side}Foot"), :3, 3]
        theirs = source[:, index[moved.joint_map.pairs[f"{side}Foot"]], :3, 3]
        assert skate_ratio(foot, np.array([0, 1.0, 0]), motion.fps, height) <= \
            skate_ratio(theirs, source_up, motion.fps, source_height) + 0.02
        for joint in (f"{side}Foot", f"{side}ToeBase"):
            track = moved.world[:, names.index(joint), 1, 3]
            assert track.min() >= np.percentile(track, 5) - 0.01 * height
