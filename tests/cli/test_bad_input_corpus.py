"""The bad-input corpus, generated here and run through the real command.

Each case: a clear one-line error and exit code 2, or exit 0 with a correct result (and
a warning where the input deserves one). Never a traceback, never a half-written output,
never a changed input.
"""
import os
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom

from kinskel_usd.mesh_files import MeshPart
from kinskel_usd.model import Markers
from kinskel_usd.sample import sample_humanoid
from kinskel_usd.usd.asset import build_asset
from usdcheck import assert_valid_usdskel

ROOT = Path(__file__).resolve().parents[2]


def _kinskel(*arguments, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "kinskel_usd", *arguments], capture_output=True,
                          text=True, cwd=cwd, timeout=600, env=env)


def _write(path, points, counts, indices, markers, *, up="Y", meters=1.0, extra=None):
    """A USD file with the mesh exactly as given, bad or not (no PolygonMesh checks)."""
    stage = Usd.Stage.CreateNew(str(path))
    raw = SimpleNamespace(points=np.asarray(points, float), face_counts=np.asarray(counts, np.int64),
                          face_indices=np.asarray(indices, np.int64))
    part = MeshPart("Body", raw)
    build_asset(stage, "Char", [part], markers, up_axis=up, meters_per_unit=meters)
    if extra:
        extra(stage)
    stage.GetRootLayer().Save()
    return path


def _humanoid():
    mesh, markers, _ = sample_humanoid()
    return mesh.points.copy(), mesh.face_counts.copy(), mesh.face_indices.copy(), markers


CASES = {}


def case(name, outcome, message=""):
    def register(make):
        CASES[name] = (make, outcome, message)
        return make
    return register


@case("mesh without faces", 2, "has no faces")
def _(path):
    points, _, _, markers = _humanoid()
    return _write(path, points[:10], [], [], markers)


@case("NaN points", 2, "not finite")
def _(path):
    points, counts, indices, markers = _humanoid()
    points[5] = np.nan
    return _write(path, points, counts, indices, markers)


@case("infinite points", 2, "not finite")
def _(path):
    points, counts, indices, markers = _humanoid()
    points[7, 1] = np.inf
    return _write(path, points, counts, indices, markers)


@case("quads and n-gons", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    quads = [list(q) for q in indices.reshape(-1, 4)]
    faces, used = [], set()
    edge_owner = {}
    for f, q in enumerate(quads):
        for k in range(4):
            edge_owner[(q[k], q[(k + 1) % 4])] = (f, k)
    for f, q in enumerate(quads):  # merge quad pairs across an edge into hexagons
        if f in used or len(faces) > 2000:
            continue
        other = edge_owner.get((q[2], q[1]))
        if other is None or other[0] in used or other[0] == f:
            continue
        g, k = other
        r = quads[g]
        # walk r from the vertex after q[1] back round to q[2]
        start = (k + 1) % 4  # r[k] = q[2], r[start] = q[1]
        ring = [r[(start + i) % 4] for i in range(1, 3)]
        faces.append([q[0], q[1]] + ring + [q[2], q[3]])
        used.update((f, g))
    faces += [q for f, q in enumerate(quads) if f not in used]
    return _write(path, points, [len(f) for f in faces], np.concatenate(faces), markers)


@case("holes", 0, "not closed")
def _(path):
    points, counts, indices, markers = _humanoid()
    quads = indices.reshape(-1, 4)
    keep = np.ones(len(quads), bool)
    keep[::97] = False  # punch small holes all over
    return _write(path, points, counts[keep], quads[keep].ravel(), markers)


@case("non-manifold edges", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    quads = indices.reshape(-1, 4)
    fin = len(points)
    points = np.vstack([points, points[quads[100][0]] + [0, 0, 0.05]])
    counts = np.concatenate([counts, [3]])
    indices = np.concatenate([indices, [quads[100][0], quads[100][1], fin]])
    return _write(path, points, counts, indices, markers)


@case("duplicate vertices", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    soup = points[indices]  # every corner its own point
    return _write(path, soup, counts, np.arange(len(indices)), markers)


@case("degenerate faces", 0, "degenerate")
def _(path):
    points, counts, indices, markers = _humanoid()
    quads = indices.reshape(-1, 4)
    extra = np.array([[quads[0][0], quads[0][0], quads[0][1]], [quads[1][0], quads[1][1], quads[1][0]]])
    counts = np.concatenate([counts, [3, 3]])
    return _write(path, points, counts, np.concatenate([indices, extra.ravel()]), markers)


@case("disconnected parts", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    box = np.array([[x, y, z] for x in (0.5, 0.6) for y in (0.0, 0.1) for z in (0.3, 0.4)], float)
    faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    indices = np.concatenate([indices, (np.array(faces) + len(points)).ravel()])
    return _write(path, np.vstack([points, box]), np.concatenate([counts, [4] * 6]), indices, markers)


@case("instanced mesh", 2, "inside an instance")
def _(path):
    points, counts, indices, markers = _humanoid()

    def instance(stage):
        proto = stage.GetPrimAtPath("/Char")
        stage.DefinePrim("/Crowd", "Xform")
        ref = stage.DefinePrim("/Crowd/Copy")
        ref.GetReferences().AddInternalReference("/Char")
        ref.SetInstanceable(True)
        stage.RemovePrim("/Char/Markers")
        del proto
    path = _write(path, points, counts, indices, markers, extra=instance)
    return path, ["--mesh", "/Crowd/Copy/Body"]


@case("mesh under a transformed parent", 0)
def _(path):
    points, counts, indices, markers = _humanoid()

    def move(stage):  # the markers, under /Char too, move with the mesh
        UsdGeom.Xformable(stage.GetPrimAtPath("/Char")).AddTranslateOp().Set(Gf.Vec3d(2, 0, 1))
    return _write(path, points, counts, indices, markers, extra=move)


@case("a parent scaled to 0 (hidden the animator's way)", 2, "its world transform flattens it")
def _(path):
    points, counts, indices, markers = _humanoid()

    def flatten(stage):
        UsdGeom.Xformable(stage.GetPrimAtPath("/Char")).AddScaleOp().Set(Gf.Vec3f(1, 0, 1))
    return _write(path, points, counts, indices, markers, extra=flatten)


@case("Z-up stage", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    turn = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)
    return _write(path, points @ turn.T, counts, indices,
                  Markers(markers.names, markers.positions @ turn.T), up="Z")


@case("tiny units", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    return _write(path, points * 1e-3, counts, indices,
                  Markers(markers.names, markers.positions * 1e-3), meters=1e3)


@case("huge units", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    return _write(path, points * 1e3, counts, indices,
                  Markers(markers.names, markers.positions * 1e3), meters=1e-3)


@case("no markers: all proposed from the mesh", 0, "")
def _(path):
    points, counts, indices, _ = _humanoid()
    return _write(path, points, counts, indices, None)


@case("no markers, proposals off", 2, "0 joint marker(s)")
def _(path):
    points, counts, indices, _ = _humanoid()
    return _write(path, points, counts, indices, None), ["--propose", "never"]


@case("one marker, proposals off", 2, "1 joint marker(s)")
def _(path):
    points, counts, indices, markers = _humanoid()
    return (_write(path, points, counts, indices, Markers(markers.names[:1], markers.positions[:1])),
            ["--propose", "never"])


@case("no markers on a sphere: not a humanoid", 2, "not a standing humanoid")
def _(path):
    import trimesh

    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.5)
    faces = np.asarray(ball.faces)
    return _write(path, np.asarray(ball.vertices), np.full(len(faces), 3), faces.ravel(), None)


@case("a marker name kinskel does not know, with proposals", 2, "is not one of the joints")
def _(path):
    points, counts, indices, markers = _humanoid()
    return _write(path, points, counts, indices, Markers(("knee_thing",), markers.positions[:1]))


@case("marker names that are not identifiers", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    names = tuple("mixamorig:" + n if i % 2 else n + ".L" for i, n in enumerate(markers.names))
    return _write(path, points, counts, indices, Markers(names, markers.positions))


@case("legs marked without a trunk: one leg would hang from the other", 1,
      "hangs from the other side")
def _(path):
    points, counts, indices, markers = _humanoid()
    keep = [i for i, n in enumerate(markers.names) if n[-5:] in ("UpLeg", "ftLeg", "htLeg")]
    return _write(path, points, counts, indices,
                  Markers(tuple(markers.names[i] for i in keep), markers.positions[keep])), \
        ["--propose", "never"]


def _sides_swapped(names, which=("",)):
    swap = {"Left": "Right", "Right": "Left"}
    return tuple(next((swap[s] + n[len(s):] for s in swap if n.startswith(s)), n)
                 if any(w in n for w in which) else n for n in names)


@case("Left and Right named from the viewer's side", 1,
      "LeftArm, LeftUpLeg on the body's right (it faces +Z, where its toes point)")
def _(path):
    points, counts, indices, markers = _humanoid()
    return _write(path, points, counts, indices,
                  Markers(_sides_swapped(markers.names), markers.positions))


@case("the arms' Left and Right swapped, the legs' right", 1, "LeftArm on the body's right")
def _(path):
    points, counts, indices, markers = _humanoid()
    return _write(path, points, counts, indices,
                  Markers(_sides_swapped(markers.names, ("Arm", "Hand")), markers.positions))


@case("only the knees given, their Left and Right swapped: the rest to propose", 2,
      "/Char/Body: the Left markers given lie on the body's right")
def _(path):
    points, counts, indices, markers = _humanoid()
    knees = [markers.names.index(n) for n in ("LeftLeg", "RightLeg")]
    return _write(path, points, counts, indices,
                  Markers(("RightLeg", "LeftLeg"), markers.positions[knees]))


@case("markers in centimetres on a stage in metres", 2,
      "of 19 markers are that far off): they span 100 times the body: in other units")
def _(path):
    points, counts, indices, markers = _humanoid()
    return _write(path, points, counts, indices, Markers(markers.names, markers.positions * 100))


def _one_marker_moved(path, name, where):
    """The humanoid with marker ``name`` moved to ``where(its position)``."""
    points, counts, indices, markers = _humanoid()
    positions = markers.positions.copy()
    positions[markers.names.index(name)] = where(positions[markers.names.index(name)])
    return _write(path, points, counts, indices, Markers(markers.names, positions))


@case("one marker typed a body's length off", 2, "marker 'LeftLeg' lies 1.")
def _(path):
    return _one_marker_moved(path, "LeftLeg", lambda p: p + [0, 0, 4.0])


@case("a locator left at the origin, between the feet", 1,
      "marker 'LeftHand' lies 0.041 of the mesh's size off its surface")
def _(path):
    return _one_marker_moved(path, "LeftHand", lambda p: 0.0 * p)


@case("a marker far from the surface", 0, "away from the surface")
def _(path):
    return _one_marker_moved(path, "LeftLeg", lambda p: p + [0, 0, 0.3])


@case("two markers at the same point", 0)
def _(path):
    points, counts, indices, markers = _humanoid()
    positions = markers.positions.copy()
    positions[markers.names.index("RightHand")] = positions[markers.names.index("RightForeArm")]
    return _write(path, points, counts, indices, Markers(markers.names, positions))


@pytest.mark.parametrize("name", sorted(CASES))
def test_rig_corpus(name, tmp_path):
    make, outcome, message = CASES[name]
    made = make(tmp_path / "input.usda")
    path, extra = made if isinstance(made, tuple) else (made, [])
    before = path.read_bytes()
    done = _kinskel("rig", str(path), "-o", str(tmp_path / "out.usda"), *extra, cwd=tmp_path)
    assert "Traceback" not in done.stderr, done.stderr
    assert done.returncode == outcome, done.stderr
    assert path.read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    if outcome:
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], lines
        assert not (tmp_path / "out.usda").exists()
    else:
        assert message in done.stderr, done.stderr
        assert_valid_usdskel(tmp_path / "out.usda")


def test_two_hundred_megabytes_of_noise_fail_fast(tmp_path):
    noise = tmp_path / "noise.bvh"
    with open(noise, "wb") as stream:
        stream.write(np.random.default_rng(1).integers(0, 256, 1 << 20, dtype=np.uint8).tobytes())
        stream.seek(200 << 20)
        stream.write(b"\0")  # 200 MB, sparse beyond the first MiB
    rigged = tmp_path / "rigged.usda"
    assert _kinskel("--quiet", "rig", str(ROOT / "samples/humanoid.usda"), "-o", str(rigged),
                    cwd=tmp_path).returncode == 0
    started = time.perf_counter()
    done = _kinskel("retarget", str(rigged), str(noise), "-o", str(tmp_path / "out.usda"), cwd=tmp_path)
    assert done.returncode == 2 and "not a BVH file" in done.stderr
    assert time.perf_counter() - started < 20
    assert not (tmp_path / "out.usda").exists()


def test_read_only_folder(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders; the check cannot fail as root")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    done = _kinskel("rig", str(ROOT / "samples/humanoid.usda"), "-o", str(locked / "out.usda"),
                    cwd=tmp_path)
    assert done.returncode == 2 and "not writable" in done.stderr
