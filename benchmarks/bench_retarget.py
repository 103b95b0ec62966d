"""Benchmark of `kinskel retarget` (prints figures).

    python benchmarks/bench_retarget.py [--runs 3]
    python benchmarks/bench_retarget.py --quality
    python benchmarks/bench_retarget.py --variants

Median time of parse + retarget + write (in process) for the 2,752-frame CMU jump onto a
skeleton rigged from the 13k MakeHuman body (target <= 1.5 s), and for a 10,000-frame clip
made by repeating the jump's frames (target <= 3 s), with the time of each part.
``--variants``: the CMU walk written as other tools write BVH (tests/bvh_variants.py), each
against the original (limb bone directions apart, root path apart), and the Rigify idle
onto the four MakeHuman bodies (limb bones against the source, frames upright).
"""
import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

import kinskel_usd  # noqa: E402
from kinskel_usd.motion.bvh import read_bvh  # noqa: E402
from realdata import DATA, import_makehuman_asset  # noqa: E402

JUMP = DATA / "motion/cmu_cgspeed/01_01_forward_jumps.bvh"


def long_clip(folder, frames):
    text = JUMP.read_text()
    head, body = text.split("MOTION")
    rows = body.strip().splitlines()[2:]
    rows = (rows * (frames // len(rows) + 1))[:frames]
    path = folder / f"long_{frames}.bvh"
    path.write_text(head + f"MOTION\nFrames: {frames}\nFrame Time: 0.008333\n" + "\n".join(rows) + "\n")
    return path


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--quality", action="store_true", help="print quality figures instead")
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="kinskel-bench-"))
    asset, _ = import_makehuman_asset(folder)
    rig = folder / "rigged.usda"
    kinskel_usd.rig_file(asset, rig)
    for clip, target in ((JUMP, 1.5), (long_clip(folder, 10_000), 3.0)):
        totals, parses = [], []
        for _ in range(args.runs):
            started = time.perf_counter()
            read_bvh(clip)
            parses.append(time.perf_counter() - started)
            started = time.perf_counter()
            report = kinskel_usd.retarget_file(rig, clip, folder / "out.usdc", overwrite=True).report
            totals.append(time.perf_counter() - started)
        print(f"{clip.name}: {report['frames']} frames; parse {statistics.median(parses):.3f} s; "
              f"parse + retarget + write (.usdc) {statistics.median(totals):.3f} s "
              f"(target <= {target} s), median of {args.runs}")
        started = time.perf_counter()
        kinskel_usd.retarget_file(rig, clip, folder / "out.usda", overwrite=True)
        print(f"  same, written as .usda: {time.perf_counter() - started:.3f} s")


if __name__ == "__main__" and "--quality" not in sys.argv and "--variants" not in sys.argv:
    main()


def quality():
    """Per clip: limb bone direction error, foot skate and floor figures."""
    import numpy as np

    from kinskel_usd.motion.bvh import world_transforms
    from kinskel_usd.motion.foot_contacts import skate_ratio
    from kinskel_usd.motion.retarget import retarget
    from motion_figures import segment_angles
    from kinskel_usd.usd.read import find_skeleton, read_skeleton
    from pxr import Usd

    folder = Path(tempfile.mkdtemp(prefix="kinskel-bench-"))
    asset, _ = import_makehuman_asset(folder)
    kinskel_usd.rig_file(asset, folder / "rigged.usda")
    stage = Usd.Stage.Open(str(folder / "rigged.usda"))
    skeleton = read_skeleton(find_skeleton(stage))
    names = list(skeleton.names)
    up = np.array([0, 1.0, 0])
    height = np.ptp(skeleton.positions @ up)
    limbs = [(f"{s}{a}", f"{s}{b}") for s in ("Left", "Right")
             for a, b in (("UpLeg", "Leg"), ("Leg", "Foot"), ("Arm", "ForeArm"), ("ForeArm", "Hand"))]
    print("quality onto the skeleton rigged from mh_base_neutral:")
    for clip in ("cmu_cgspeed/02_01_walk.bvh", "cmu_cgspeed/05_06_modern_dance.bvh",
                 "cmu_cgspeed/01_01_forward_jumps.bvh", "cmu_3dsmax/131_01_start_walk_stop.bvh",
                 "makehuman/walk1.bvh"):
        motion = read_bvh(DATA / "motion" / clip)
        moved = retarget(motion, skeleton)
        source = world_transforms(motion)[moved.source_frames]
        source_up = np.array(moved.report["source_up"])
        index = {n: i for i, n in enumerate(motion.names)}
        angles = segment_angles(moved.world, names, source, motion.names, moved.joint_map.pairs,
                                source_up, limbs)
        source_height = np.ptp(source[0, :, :3, 3] @ source_up)
        skates = []
        for side in ("Left", "Right"):
            ours = moved.world[:, names.index(f"{side}Foot"), :3, 3]
            theirs = source[:, index[moved.joint_map.pairs[f"{side}Foot"]], :3, 3]
            skates.append((skate_ratio(theirs, source_up, motion.fps, source_height),
                           skate_ratio(ours, up, motion.fps, height)))
        print(f"  {clip:40s} limbs {angles.mean():.2f} deg mean, {np.percentile(angles, 95):.2f} p95; "
              "skate source/ours " + ", ".join(f"{s:.3f}/{o:.3f}" for s, o in skates))


if __name__ == "__main__" and "--quality" in sys.argv:
    quality()


def variants():
    """Other writings of the CMU walk against the original; the Rigify idle on four bodies."""
    import numpy as np

    from bvh_variants import along_x, cut, renamed, root_from_offset, with_root_above
    from kinskel_usd.motion.bvh import format_bvh, parse_bvh, world_transforms
    from kinskel_usd.motion.retarget import retarget
    from kinskel_usd.motion.source_clip import source_facts
    from motion_figures import segment_angles
    from realdata import makehuman_skeleton

    limbs = [(f"{s}{a}", f"{s}{b}") for s in ("Left", "Right")
             for a, b in (("UpLeg", "Leg"), ("Leg", "Foot"), ("Arm", "ForeArm"), ("ForeArm", "Hand"))]
    target = makehuman_skeleton("mh_base_neutral")
    names = list(target.names)
    walk = read_bvh(DATA / "motion/cmu_cgspeed/02_01_walk.bvh")
    original = retarget(walk, target, foot_fix=False)
    print("the CMU walk written another way, onto mh_base_neutral, against the original:")
    for label, make, shift in (
            ("Mixamo, Beta: namespace", lambda m: renamed(m, namespace="Beta:"), 0),
            ("Mixamo, mixamorig1: namespace", lambda m: renamed(m, namespace="mixamorig1:"), 0),
            ("Rigify names", lambda m: renamed(m, "rigify"), 0),
            ("Unity/Bandai-Namco names", lambda m: renamed(m, "unity"), 0),
            ("Unreal names", lambda m: renamed(m, "unreal"), 0),
            ("Character1_ prefix", lambda m: renamed(m, namespace="Character1_"), 0),
            ("bones along +X, 6 channels", along_x, 0),
            ("Root above the hips", with_root_above, 0),
            ("root from the OFFSET", root_from_offset, 0),
            ("starts mid-stride (40 frames cut)", lambda m: cut(m, 40), 40)):
        clip = parse_bvh(format_bvh(make(walk)))
        moved = retarget(clip, target, foot_fix=False)
        ours = {int(f) + shift: i for i, f in enumerate(moved.source_frames)}
        theirs = {int(f): i for i, f in enumerate(original.source_frames)}
        common = sorted(set(ours) & set(theirs))

        def directions(result, at):
            d = np.stack([result.world[at, names.index(b), :3, 3] - result.world[at, names.index(a), :3, 3]
                          for a, b in limbs], axis=1)
            return d / np.linalg.norm(d, axis=2)[..., None]

        a = directions(moved, [ours[f] for f in common])
        b = directions(original, [theirs[f] for f in common])
        apart = np.degrees(np.arccos(np.clip(np.einsum("fsk,fsk->fs", a, b), -1, 1)))
        root = names.index("Hips")
        p = moved.world[[ours[f] for f in common], root, :3, 3]
        q = original.world[[theirs[f] for f in common], root, :3, 3]
        p, q = p - p[0], q - q[0]
        error = np.linalg.norm(p - q, axis=1).max() / np.linalg.norm(q, axis=1).max()
        print(f"  {label:36s} limbs {apart.mean():.3f} deg apart (max {apart.max():.2f}); "
              f"root path {100 * error:.2f} % of its extent")
    idle = read_bvh(DATA / "motion/rigify_reactidle/003_genuine.bvh")
    print("the Rigify idle (003_genuine.bvh) onto each MakeHuman body:")
    for name in ("mh_base_neutral", "mh_male_young_average", "mh_female_young_average",
                 "mh_female_young_athletic"):
        rig = makehuman_skeleton(name)
        started = time.perf_counter()
        moved = retarget(idle, rig)
        seconds = time.perf_counter() - started
        source = world_transforms(source_facts(idle)[1])[moved.source_frames]
        angles = segment_angles(moved.world, rig.names, source, idle.names, moved.joint_map.pairs,
                                moved.report["source_up"], [s for s in limbs if "Hand" not in s[1]])
        heights = moved.world[:, :, 1, 3]
        ids = [list(rig.names).index(n) for n in ("LeftFoot", "RightFoot")]
        upright = np.mean(heights[:, list(rig.names).index("Head")] > heights[:, ids].max(axis=1))
        print(f"  {name:26s} limbs {angles.mean():.2f} deg mean ({np.percentile(angles, 95):.2f} p95); "
              f"upright in {100 * upright:.0f} % of {len(moved.world)} frames; "
              f"up {moved.report['source_up']}, root {moved.report['source_root_positions']}, "
              f"units {moved.report['source_units']}; {seconds:.2f} s")


if __name__ == "__main__" and "--variants" in sys.argv:
    variants()
