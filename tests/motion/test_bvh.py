"""The BVH reader: exact forward kinematics, the quirks of real files, broken files."""
import numpy as np
import pytest

from bvh_fixtures import JOINTS, bvh_text, reference_positions
from kinskel_usd.errors import BadInputError
from kinskel_usd.motion.bvh import parse_bvh, read_bvh, world_transforms
from realdata import DATA

MOTION = DATA / "motion"


@pytest.mark.parametrize("order", ["ZYX", "ZXY", "XYZ", "YXZ"])
def test_world_positions_match_an_independent_implementation(order):
    text, values = bvh_text(order, frames=7)
    motion = parse_bvh(text)
    ours = world_transforms(motion)[:, :, :3, 3]
    theirs = reference_positions(values, order)
    assert np.abs(ours - theirs).max() <= 1e-9 * np.abs(theirs).max()


def test_reader_reads_the_hierarchy_and_frame_rate():
    text, values = bvh_text("ZXY", frames=3, frame_time=".0083333")
    motion = parse_bvh(text)
    assert motion.names == tuple(j[0] for j in JOINTS)
    assert motion.parents.tolist() == [-1, 0, 1, 1, 3]
    assert motion.channels[4] == ("Yposition", "Zrotation", "Xrotation", "Yrotation")
    assert np.allclose(motion.end_sites[2], [0, 0.5, 0])
    assert motion.frames == 3 and motion.fps == pytest.approx(120, rel=1e-4)
    assert np.array_equal(motion.values, values)
    assert parse_bvh(text, fps=60).fps == 60


def _quirky(text):
    """Every formatting quirk of real files at once."""
    text = text.replace("\n", "\r\n").replace("JOINT", "joint").replace("End Site", "End site")
    text = text.replace("Xposition", "XPOSITION").replace("Frames: ", "Frames:\t")
    text = text.replace("Frame Time: 0.0333333", "Frame Time:.0333333")
    head, motion = text.split("MOTION")
    rows = motion.strip().split("\r\n")
    wrapped = []
    for row in rows[2:]:
        numbers = row.split()
        numbers = [f"{float(x):e}" for x in numbers]  # scientific notation
        wrapped.append(" ".join(numbers[:5]) + "\r\n\t" + " ".join(numbers[5:]))  # wrapped rows
    return "\ufeff" + head + "MOTION\r\n\r\n" + "\r\n".join(rows[:2]) + "\r\n" + "\r\n".join(wrapped) + "\r\n"


def test_formatting_quirks_read_the_same():
    text, values = bvh_text("ZYX", frames=4)
    plain, quirky = parse_bvh(text), parse_bvh(_quirky(text))
    assert plain.names == quirky.names and plain.channels == quirky.channels
    assert np.allclose(plain.values, quirky.values, rtol=1e-6) and quirky.fps == plain.fps
    assert quirky.warnings == ()


def test_names_with_spaces_and_colons_and_several_roots():
    text, _ = bvh_text("ZYX", frames=2)
    text = text.replace("ROOT Hips", "ROOT mixamorig:Hips").replace("JOINT Arm", "JOINT Bip01 L UpperArm")
    head, rest = text.split("MOTION")
    second = head.replace("HIERARCHY", "").replace("mixamorig:Hips", "Prop").split("JOINT")[0] + "}\n"
    second = second.rstrip() + "\n"
    # a second root (a prop with 6 channels and no children)
    prop = "ROOT Prop\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\n"
    lines = rest.strip().split("\n")
    rows = [line + " 1 2 3 10 20 30" for line in lines[2:]]
    motion = parse_bvh(head + prop + "MOTION\n" + "\n".join(lines[:2] + rows) + "\n")
    assert motion.names[0] == "mixamorig:Hips" and "Bip01 L UpperArm" in motion.names
    assert motion.names[-1] == "Prop" and motion.parents[-1] == -1
    assert np.allclose(world_transforms(motion)[:, -1, :3, 3], [1, 2, 3])


@pytest.mark.parametrize("damage, warning", [
    (lambda t: t.rstrip().rsplit(" ", 3)[0] + "\n", "incomplete"),
    (lambda t: t.replace("Frames: 6", "Frames: 10"), "Frames says 10"),
    (lambda t: t.replace("Frames: 6", "Frames: 2"), "Frames says 2"),
    (lambda t: t.replace("Frame Time: 0.0333333\n", ""), "no usable Frame Time"),
])
def test_broken_motion_gives_a_warning_and_the_readable_part(damage, warning):
    text, values = bvh_text("ZYX", frames=6)
    with pytest.warns(UserWarning) as caught:
        motion = parse_bvh(damage(text))
    assert any(warning in str(w.message) for w in caught), [str(w.message) for w in caught]
    assert np.isfinite(motion.values).all() and motion.frames in (5, 6)
    assert np.allclose(motion.values, values[:motion.frames])


@pytest.mark.parametrize("bad", ["nan", "-1.#IND", "1.#QNAN", "inf"])
def test_non_finite_values_are_repaired_from_neighbours(bad):
    text, values = bvh_text("ZYX", frames=5)
    lines = text.split("\n")
    row = lines[-4].split()  # frame 2 of 0..4
    row[7] = bad
    lines[-4] = " ".join(row)
    with pytest.warns(UserWarning, match="non-finite"):
        motion = parse_bvh("\n".join(lines))
    assert np.isfinite(motion.values).all()
    assert motion.values[2, 7] == pytest.approx((values[1, 7] + values[3, 7]) / 2)


@pytest.mark.parametrize("cut", [4, 200])
def test_a_frame_line_cut_short_or_run_on_is_repaired_and_the_frames_after_it_kept(cut):
    """A frame line with too few values (or too many: two run together) is one frame to
    repair from its neighbours; the values are not read on into the next frames, every
    one of which would then have its channels shifted."""
    text, values = bvh_text("ZYX", frames=6)
    lines = text.split("\n")
    row = lines[-5].split()  # frame 2 of 0..5
    lines[-5] = " ".join((row + row)[:cut])
    with pytest.warns(UserWarning) as caught:
        motion = parse_bvh("\n".join(lines))
    said = [str(w.message) for w in caught]
    assert any(f"frame 3 holds {min(cut, 2 * len(row))}" in m for m in said), said
    assert not any("non-finite" in m or "incomplete" in m for m in said), said
    assert motion.frames == 6
    keep = [0, 1, 3, 4, 5]
    assert np.allclose(motion.values[keep], values[keep])
    assert np.allclose(motion.values[2], (values[1] + values[3]) / 2)


@pytest.mark.parametrize("text, message", [
    ("hello world", "no HIERARCHY"),
    ("HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 0.1\n", "no joints"),
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\n", "no MOTION"),
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", "no complete frame"),
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\n", "OFFSET needs 3"),
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Wobble\n}\nMOTION\n", "unknown channel"),
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n", "ends inside joint 'A'"),
])
def test_unreadable_files_are_refused_clearly(text, message):
    with pytest.raises(BadInputError, match=message):
        parse_bvh(text)


def test_noise_fails_fast(tmp_path):
    noise = tmp_path / "noise.bvh"
    noise.write_bytes(np.random.default_rng(0).integers(0, 256, 3 << 20, dtype=np.uint8).tobytes())
    with pytest.raises(BadInputError, match="not a BVH file"):
        read_bvh(noise)


@pytest.mark.parametrize("path, joints, frames, fps", [
    ("cmu_cgspeed/02_01_walk.bvh", 31, 343, 120),
    ("cmu_cgspeed/05_06_modern_dance.bvh", 31, 885, 120),
    ("cmu_cgspeed/01_01_forward_jumps.bvh", 31, 2752, 120),
    ("cmu_3dsmax/131_01_start_walk_stop.bvh", 31, 994, 120),
    ("makehuman/walk1.bvh", 75, 14, 24),
])
def test_real_files_read_without_warnings(path, joints, frames, fps):
    if not MOTION.is_dir():
        pytest.skip(f"real data not found at {MOTION}")
    motion = read_bvh(MOTION / path)
    assert len(motion.names) == joints and motion.frames == frames
    assert motion.fps == pytest.approx(fps, rel=1e-3) and motion.warnings == ()
    assert np.isfinite(world_transforms(motion)).all()
