"""Clips from outside CMU onto rigged bodies, and the checks that refuse what cannot be
vouched for: upside down, a limb off its source, a root that stays while the source walks,
a clip with no legs or random rotations."""
from dataclasses import replace

import numpy as np
import pytest

from bvh_fixtures import bvh_text
from kinskel_usd.errors import BadInputError, ImplausibleMotionError
from kinskel_usd.motion.bvh import parse_bvh, read_bvh, world_transforms
from kinskel_usd.motion.retarget import retarget
from kinskel_usd.motion.source_clip import source_facts
from motion_figures import segment_angles
from realdata import DATA, makehuman_skeleton, need_data

BODIES = ["mh_base_neutral", "mh_male_young_average", "mh_female_young_average",
          "mh_female_young_athletic"]
LIMBS = [(f"{s}{a}", f"{s}{b}") for s in ("Left", "Right")
         for a, b in (("UpLeg", "Leg"), ("Leg", "Foot"), ("Arm", "ForeArm"))]
RIGIFY = "motion/rigify_reactidle/003_genuine.bvh"
WALK = "motion/cmu_cgspeed/02_01_walk.bvh"


@pytest.fixture(scope="module")
def base():
    return makehuman_skeleton("mh_base_neutral")


@pytest.mark.parametrize("name", BODIES)
def test_the_rigify_idle_stands_upright_with_its_limbs(name):
    need_data()
    skeleton = makehuman_skeleton(name)
    motion = read_bvh(DATA / RIGIFY)
    moved = retarget(motion, skeleton)
    assert moved.report["source_up"] == [0.0, 1.0, 0.0] and moved.report["source_up_sure"]
    assert moved.report["source_root_positions"] == "offset"
    assert moved.report["source_units"] == "m"
    source = world_transforms(source_facts(motion)[1])[moved.source_frames]
    angles = segment_angles(moved.world, skeleton.names, source, motion.names,
                            moved.joint_map.pairs, moved.report["source_up"], LIMBS)
    assert angles.mean() <= 3.0, angles.mean()
    names = list(skeleton.names)
    heights = moved.world[:, :, 1, 3]
    feet = heights[:, [names.index("LeftFoot"), names.index("RightFoot")]].max(axis=1)
    assert (heights[:, names.index("Head")] > feet).all()
    assert moved.report["check_faults"] == []


def test_units_are_told_from_the_skeletons_height():
    need_data()
    assert source_facts(read_bvh(DATA / WALK))[0].units == "cmu"
    assert source_facts(read_bvh(DATA / "motion/makehuman/walk1.bvh"))[0].units == "dm"
    walk = read_bvh(DATA / WALK)
    in_cm = replace(walk, offsets=walk.offsets * 5.6444, values=np.where(
        [c.endswith("position") for joint in walk.channels for c in joint],
        walk.values * 5.6444, walk.values))
    assert source_facts(in_cm)[0].units == "cm"


def test_a_wrong_up_axis_is_refused_unless_forced(base):
    need_data()
    motion = read_bvh(DATA / RIGIFY)
    with pytest.raises(ImplausibleMotionError, match="head is below its feet in 100%"):
        retarget(motion, base, source_up=(0.0, -1.0, 0.0))
    with pytest.warns(UserWarning, match="written anyway"):
        moved = retarget(motion, base, source_up=(0.0, -1.0, 0.0), force=True)
    assert moved.report["check_faults"]


def test_a_map_that_puts_a_knee_on_the_spine_is_refused(base):
    need_data()
    motion = read_bvh(DATA / WALK)
    good = retarget(motion, base, foot_fix=False).joint_map.pairs
    bad = dict(good, LeftLeg="Spine1")
    with pytest.raises(ImplausibleMotionError, match="'LeftUpLeg' points .* from the source's own left thigh"):
        retarget(motion, base, joint_map=bad, foot_fix=False)


def test_a_root_that_stays_while_the_source_walks_is_refused(base):
    need_data()
    walk = read_bvh(DATA / WALK)
    # a static Reference joint above the travelling Hips, and the target's hips put on it
    still = replace(walk, names=("Reference",) + walk.names,
                    parents=np.concatenate([[-1], np.where(walk.parents < 0, 0, walk.parents + 1)]),
                    offsets=np.vstack([np.zeros(3), walk.offsets]),
                    channels=(("Zrotation", "Yrotation", "Xrotation"),) + walk.channels,
                    end_sites={j + 1: v for j, v in walk.end_sites.items()},
                    values=np.hstack([np.zeros((walk.frames, 3)), walk.values]))
    pairs = retarget(walk, base, foot_fix=False).joint_map.pairs
    with pytest.raises(ImplausibleMotionError, match="root covers 0%"):
        retarget(still, base, joint_map=dict(pairs, Hips="Reference"), foot_fix=False)
    assert retarget(still, base, foot_fix=False).joint_map.pairs["Hips"] == "Hips"


def test_a_clip_with_no_legs_or_random_rotations_is_refused(base):
    text, _ = bvh_text(frames=30)  # hips, spine, head and one arm, turned at random
    with pytest.raises(BadInputError, match="no legs"):
        retarget(parse_bvh(text), base)
    need_data()
    walk = read_bvh(DATA / WALK)
    rng = np.random.default_rng(3)
    rotations = np.array([c.endswith("rotation") for joint in walk.channels for c in joint])
    noisy = replace(walk, values=np.where(rotations, rng.uniform(-180, 180, walk.values.shape),
                                          walk.values))
    with pytest.raises(ImplausibleMotionError):
        retarget(noisy, base)
