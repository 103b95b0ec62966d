"""The CMU walk written as other tools write BVH retargets to the same motion: other
namings behind namespaces, a rest pose with bones along +X and six channels everywhere, a
root joint above the hips carrying the travel, root positions measured from the OFFSET,
a clip that starts mid-stride."""
import warnings

import numpy as np
import pytest

from bvh_variants import along_x, cut, renamed, root_from_offset, with_root_above
from kinskel_usd.motion.bvh import format_bvh, parse_bvh, read_bvh
from kinskel_usd.motion.retarget import retarget
from realdata import DATA, makehuman_skeleton, need_data

LIMBS = [(f"{s}{a}", f"{s}{b}") for s in ("Left", "Right")
         for a, b in (("UpLeg", "Leg"), ("Leg", "Foot"), ("Arm", "ForeArm"), ("ForeArm", "Hand"))]
CUT = 40

VARIANTS = {
    "Mixamo names in a Beta: namespace": lambda m: renamed(m, namespace="Beta:"),
    "Mixamo names in a mixamorig1: namespace": lambda m: renamed(m, namespace="mixamorig1:"),
    "Rigify names": lambda m: renamed(m, "rigify"),
    "Unity / Bandai-Namco names": lambda m: renamed(m, "unity"),
    "Unreal names": lambda m: renamed(m, "unreal"),
    "a prefix shared by every joint": lambda m: renamed(m, namespace="Character1_"),
    "bones along +X at rest, six channels on every joint": along_x,
    "a Root joint above the hips carrying the travel": with_root_above,
    "root positions from the OFFSET": root_from_offset,
    "starts mid-stride": lambda m: cut(m, CUT),
    "all of them at once": lambda m: renamed(root_from_offset(with_root_above(along_x(cut(m, CUT)),
                                                                           "joint_Root")), "unity"),
}


@pytest.fixture(scope="module")
def skeleton():
    return makehuman_skeleton()


@pytest.fixture(scope="module")
def original(skeleton):
    need_data()
    motion = read_bvh(DATA / "motion/cmu_cgspeed/02_01_walk.bvh")
    return motion, retarget(motion, skeleton, foot_fix=False)


def _directions(moved, names):
    index = list(names)
    out = []
    for a, b in LIMBS:
        d = moved.world[:, index.index(b), :3, 3] - moved.world[:, index.index(a), :3, 3]
        out.append(d / np.linalg.norm(d, axis=1)[:, None])
    return np.stack(out, axis=1)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_the_same_motion_written_another_way(variant, skeleton, original, tmp_path):
    motion, expected = original
    written = tmp_path / "variant.bvh"
    written.write_text(format_bvh(VARIANTS[variant](motion)))
    clip = parse_bvh(written.read_text(), name=str(written))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        moved = retarget(clip, skeleton, foot_fix=False)
    assert not [w for w in caught if "unsure" in str(w.message)]
    shift = CUT if "mid-stride" in variant or "all of them" in variant else 0
    ours = {int(f) + shift: i for i, f in enumerate(moved.source_frames)}
    theirs = {int(f): i for i, f in enumerate(expected.source_frames)}
    common = sorted(set(ours) & set(theirs))
    assert len(common) > 0.8 * len(theirs) - shift
    a = _directions(moved, skeleton.names)[[ours[f] for f in common]]
    b = _directions(expected, skeleton.names)[[theirs[f] for f in common]]
    angles = np.degrees(np.arccos(np.clip(np.einsum("fsk,fsk->fs", a, b), -1, 1)))
    assert angles.mean() <= 1.0, angles.mean()
    root = list(skeleton.names).index("Hips")
    path = moved.world[[ours[f] for f in common], root, :3, 3]
    expected_path = expected.world[[theirs[f] for f in common], root, :3, 3]
    path, expected_path = path - path[0], expected_path - expected_path[0]
    extent = np.linalg.norm(expected_path, axis=1).max()
    assert np.linalg.norm(path - expected_path, axis=1).max() <= 0.05 * extent
