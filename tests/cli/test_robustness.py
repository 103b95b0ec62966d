"""Bad input through the real command, fuzzed readers, and byte-identical outputs."""
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kinskel_usd.cli.main import main
from kinskel_usd.errors import BadInputError
from kinskel_usd.marker_files import read_markers_json
from kinskel_usd.motion.bvh import parse_bvh
from realdata import DATA

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "samples" / "humanoid.usda"
WALK = DATA / "motion/makehuman/walk1.bvh"
#: Examples per fuzz test: 150 in CI; benchmarks/fuzz.py runs more through the variable.
FUZZ_EXAMPLES = int(__import__("os").environ.get("KINSKEL_FUZZ_EXAMPLES", "150"))


def _run(*arguments, cwd):
    import os

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "kinskel_usd", *arguments], capture_output=True,
                          text=True, cwd=cwd, timeout=300, env=env)


@pytest.mark.parametrize("case, arguments, message", [
    ("not usd", ["rig", "{txt}", "-o", "out.usda"], "not a USD file"),
    ("empty stage", ["rig", "{empty}", "-o", "out.usda"], "no Mesh prim"),
    ("markers twice", ["rig", "{sample}", "-o", "out.usda", "--markers", "{twice}"], "given twice"),
    ("markers not json", ["rig", "{sample}", "-o", "out.usda", "--markers", "{txt}"], "not JSON"),
    ("bvh garbage", ["retarget", "{rigged}", "{txt}", "-o", "out.usda"], "not a BVH file"),
    ("bvh no frames", ["retarget", "{rigged}", "{noframes}", "-o", "out.usda"], "no complete frame"),
    ("output folder missing", ["rig", "{sample}", "-o", "missing/out.usda"], "does not exist"),
    ("output is input", ["rig", "{sample}", "-o", "{sample}"], "output is the input"),
    ("unknown joint", ["pose", "{rigged}", "--joint", "Wing", "--rotate", "X", "9", "-o", "out.usda"],
     "no joint 'Wing'"),
])
def test_bad_input_through_the_command(case, arguments, message, tmp_path):
    (tmp_path / "notes.txt").write_text("just some text\n")
    (tmp_path / "empty.usda").write_text("#usda 1.0\n")
    (tmp_path / "twice.json").write_text('{"Hips": [0, 1, 0], "Hips": [0, 1, 1]}')
    (tmp_path / "noframes.bvh").write_text(
        "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n")
    sample = tmp_path / "sample.usda"
    sample.write_bytes(SAMPLE.read_bytes())
    rigged = tmp_path / "rigged.usda"
    if "{rigged}" in arguments:
        assert main(["--quiet", "rig", str(sample), "-o", str(rigged)]) == 0
    values = {"txt": "notes.txt", "empty": "empty.usda", "twice": "twice.json", "sample": str(sample),
              "rigged": str(rigged), "noframes": "noframes.bvh"}
    before = {p: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    done = _run(*[a.format(**values) for a in arguments], cwd=tmp_path)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in done.stderr, lines
    assert not (tmp_path / "out.usda").exists()
    assert {p: p.read_bytes() for p in before} == before  # inputs untouched
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left


def test_debug_shows_the_traceback(tmp_path):
    done = _run("--debug", "rig", "missing.usda", "-o", "out.usda", cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" in done.stderr


def test_outputs_are_byte_identical_for_the_same_input(tmp_path):
    for name in ("a", "b"):
        assert main(["--quiet", "rig", str(SAMPLE), "-o", str(tmp_path / f"{name}.usda"),
                     "--no-cache"]) == 0
    assert (tmp_path / "a.usda").read_bytes() == (tmp_path / "b.usda").read_bytes()
    if WALK.is_file():
        for name in ("a", "b"):
            assert main(["--quiet", "retarget", str(tmp_path / "a.usda"), str(WALK), "-o",
                         str(tmp_path / f"walk_{name}.usda")]) == 0
        assert hashlib.sha256((tmp_path / "walk_a.usda").read_bytes()).digest() == \
            hashlib.sha256((tmp_path / "walk_b.usda").read_bytes()).digest()


def _mutations(data):
    """Byte-level mutations of a real file: cuts, insertions, flips, duplicated spans."""
    return st.lists(st.tuples(st.sampled_from(["cut", "insert", "flip", "repeat"]),
                              st.integers(0, len(data) - 1), st.integers(1, 64),
                              st.binary(min_size=1, max_size=16)), min_size=1, max_size=6)


def _mutate(data, edits):
    data = bytearray(data)
    for kind, at, size, junk in edits:
        at = min(at, max(len(data) - 1, 0))
        if kind == "cut":
            del data[at:at + size]
        elif kind == "insert":
            data[at:at] = junk
        elif kind == "flip" and data:
            data[at] ^= 0xFF
        elif kind == "repeat":
            data[at:at] = data[at:at + size]
    return bytes(data)


@pytest.mark.skipif(not WALK.is_file(), reason="real data not found")
@settings(max_examples=FUZZ_EXAMPLES, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzzed_bvh_gives_a_motion_or_our_error(data):
    original = WALK.read_bytes()
    mutated = _mutate(original, data.draw(_mutations(original)))
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            motion = parse_bvh(mutated.decode("utf-8", errors="replace"))
    except BadInputError:
        return
    assert np.isfinite(motion.values).all() and motion.frames >= 1


@settings(max_examples=FUZZ_EXAMPLES, deadline=2000)
@given(st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_fuzzed_markers_give_markers_or_our_error(tmp_path_factory, blob):
    path = tmp_path_factory.mktemp("m") / "markers.json"
    base = json.dumps({"Hips": [0, 1, 0], "LeftLeg": [0.1, 0.5, 0.05]}).encode()
    path.write_bytes(base[: len(base) // 2] + blob if blob[:1] != b"{" else blob)
    try:
        markers = read_markers_json(path)
    except BadInputError:
        return
    assert np.isfinite(markers.positions).all()


def test_layer_output_holds_only_the_new_opinions(tmp_path):
    from pxr import Sdf, Usd, UsdGeom, UsdSkel

    from usdcheck import assert_valid_usdskel

    asset = tmp_path / "asset" / "humanoid.usda"
    asset.parent.mkdir()
    asset.write_bytes(SAMPLE.read_bytes())
    (tmp_path / "shots").mkdir()
    rig_layer = tmp_path / "shots" / "rig.usda"
    assert main(["--quiet", "rig", str(asset), "-o", str(rig_layer), "--layer"]) == 0
    layer = Sdf.Layer.FindOrOpen(str(rig_layer))
    assert list(layer.subLayerPaths) == ["../asset/humanoid.usda"]
    body = layer.GetPrimAtPath("/Humanoid/Body")
    assert body.specifier == Sdf.SpecifierOver and "points" not in body.attributes
    assert rig_layer.stat().st_size < asset.stat().st_size
    assert_valid_usdskel(rig_layer)
    stage = Usd.Stage.Open(str(rig_layer))
    assert stage.GetPrimAtPath("/Humanoid").IsA(UsdSkel.Root)
    assert UsdGeom.GetStageUpAxis(stage) == "Y" and stage.GetDefaultPrim().GetName() == "Humanoid"
    if WALK.is_file():
        walk_layer = tmp_path / "shots" / "walk.usda"
        assert main(["--quiet", "retarget", str(rig_layer), str(WALK), "-o", str(walk_layer),
                     "--layer"]) == 0
        assert list(Sdf.Layer.FindOrOpen(str(walk_layer)).subLayerPaths) == ["rig.usda"]
        assert_valid_usdskel(walk_layer)


def test_same_skeleton_at_any_scale_and_up_axis():
    import warnings

    from kinskel_usd.model import Markers, PolygonMesh
    from kinskel_usd.options import RigOptions
    from kinskel_usd.pipeline.rig import rig_mesh
    from kinskel_usd.sample import sample_humanoid

    mesh, markers, _ = sample_humanoid()
    turn = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # +Y up -> +Z up
    results = {}
    for key, scale, rotation, up in (("x1", 1.0, np.eye(3), (0, 1, 0)), ("x0.001", 1e-3, np.eye(3), (0, 1, 0)),
                                     ("x1000", 1e3, np.eye(3), (0, 1, 0)), ("z-up", 1.0, turn, (0, 0, 1))):
        points = mesh.points @ rotation.T * scale
        found = Markers(markers.names, markers.positions @ rotation.T * scale)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rigged = rig_mesh(PolygonMesh(points, mesh.face_counts, mesh.face_indices), found, up=up,
                              options=RigOptions(use_cache=False))
        results[key] = (rigged, scale, rotation)
    reference = results["x1"][0]
    size = np.ptp(reference.skeleton.positions, axis=0).max()
    for key, (rigged, scale, rotation) in results.items():
        assert rigged.skeleton.names == reference.skeleton.names, key
        back = (rigged.skeleton.positions / scale) @ rotation
        assert np.abs(back - reference.skeleton.positions).max() <= 1e-4 * size, key
