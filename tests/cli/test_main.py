"""The kinskel command, through main() and as the installed executable."""
import hashlib
import json
import os
import shutil
import subprocess
import sys

import pytest

from kinskel_usd.cli.main import main
from realdata import MESHES, need_data
from usdcheck import assert_valid_usdskel


@pytest.fixture(scope="module")
def sample_asset(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sample")
    assert main(["--quiet", "sample", "-o", str(folder)]) == 0
    return folder / "humanoid.usda"


def test_rig_the_sample_writes_a_valid_rig_and_report(sample_asset, tmp_path, capsys):
    output, report = tmp_path / "rigged.usda", tmp_path / "rig.json"
    before = hashlib.sha256(sample_asset.read_bytes()).hexdigest()
    assert main(["rig", str(sample_asset), "-o", str(output), "--report", str(report)]) == 0
    assert "19 joints" in capsys.readouterr().out
    assert_valid_usdskel(output)
    assert len(json.loads(report.read_text())["joints"]) == 19
    assert hashlib.sha256(sample_asset.read_bytes()).hexdigest() == before


def test_spine_in_the_back_moves_the_trunk_joints_only(sample_asset, tmp_path):
    positions = {}
    for spine in ("middle", "back"):
        report = tmp_path / f"{spine}.json"
        assert main(["--quiet", "rig", str(sample_asset), "-o", str(tmp_path / f"{spine}.usda"),
                     "--spine", spine, "--report", str(report)]) == 0
        joints = json.loads(report.read_text())["joints"]
        positions[spine] = {j["name"]: j["position"] for j in joints}
    # the sample faces +Z: back is -Z
    behind = {n: positions["middle"][n][2] - positions["back"][n][2] for n in positions["back"]}
    assert all(behind[n] > 0.01 for n in ("Spine", "Spine1", "Neck", "Head")), behind
    assert all(abs(behind[n]) < 1e-9 for n in behind if "Left" in n or "Right" in n), behind


def test_import_then_rig_a_real_obj(tmp_path):
    need_data()
    markers = {"LeftLeg": [1.58, -3.69, 0.95], "LeftFoot": [2.2, -7.45, 0.7],
               "LeftUpLeg": [1.1, 0.49, 1.3], "Hips": [0.0, 0.73, 1.4]}
    (tmp_path / "m.json").write_text(json.dumps(markers))
    asset, output = tmp_path / "body.usda", tmp_path / "rigged.usda"
    assert main(["import", str(MESHES / "makehuman/mh_base_neutral.obj"), "--markers",
                 str(tmp_path / "m.json"), "--up-axis", "Y", "--meters-per-unit", "0.1",
                 "-o", str(asset)]) == 0
    assert main(["rig", str(asset), "-o", str(output)]) == 0
    assert_valid_usdskel(output)


@pytest.mark.parametrize("arguments, message", [
    (["rig", "missing.usda", "-o", "out.usda"], "missing.usda: no such file"),
    (["rig", "{asset}", "-o", "{asset}"], "output is the input file"),
    (["rig", "{asset}", "-o", "nowhere/out.usda"], "does not exist"),
    (["rig", "{asset}", "-o", "out.txt"], "output must end in"),
    (["rig", "{asset}", "-o", "out.usda", "--mesh", "/Nope"], "</Nope> is not a Mesh prim"),
    (["rig", "{asset}", "-o", "out.usda", "--markers", "{bad_json}"], "not JSON"),
    (["rig", "{asset}", "-o", "out.usda", "--markers", "{one_marker}", "--propose", "never"],
     "needs at least 2"),
    (["rig", "{asset}", "-o", "out.usda", "--front", "sideways"], "an axis must be X, Y or Z"),
    (["rig", "{not_usd}", "-o", "out.usda"], "not a USD file (kinskel reads .usda, .usdc, .usd "
     "and .usdz)"),
    (["rig", "{mesh_file}", "-o", "out.usda"], "a mesh file, not USD; make it a USD asset first: "
     "kinskel import body.obj -o body.usda"),
    (["import", "{not_usd}", "-o", "out.usda"], "unknown mesh format"),
    (["rig", "{fbx}", "-o", "out.usda"], "(kinskel reads .usda, .usdc, .usd and .usdz; export "
     "FBX as glTF, OBJ or USD from its program)"),
    (["import", "{fbx}", "-o", "out.usda"], "; export FBX as glTF, OBJ or USD from its program"),
])
def test_bad_input_is_one_line_and_exit_code_2(arguments, message, sample_asset, tmp_path,
                                               capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.json").write_text("{not json")
    (tmp_path / "one.json").write_text(json.dumps({"Hips": [0, 1, 0]}))
    (tmp_path / "notes.txt").write_text("hello")
    (tmp_path / "body.fbx").write_bytes(b"Kaydara FBX Binary  \x00")
    (tmp_path / "body.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    asset = tmp_path / "asset.usda"
    shutil.copy(sample_asset, asset)
    values = {"asset": str(asset), "bad_json": "bad.json", "one_marker": "one.json",
              "not_usd": "notes.txt", "mesh_file": "body.obj", "fbx": "body.fbx"}
    before = asset.read_bytes()
    code = main([a.format(**values) for a in arguments])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0], err
    assert asset.read_bytes() == before
    assert not (tmp_path / "out.usda").exists()


def test_installed_command_runs():
    exe = shutil.which("kinskel")
    if exe is None:
        pytest.skip("the kinskel command is not installed in this environment")
    done = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "rig" in done.stdout


def test_module_entry_point_reports_errors_with_exit_code(tmp_path):
    done = subprocess.run([sys.executable, "-m", "kinskel_usd", "rig", str(tmp_path / "x.usda"),
                           "-o", str(tmp_path / "y.usda")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "no such file" in done.stderr


def test_committed_sample_is_what_the_generator_writes(tmp_path):
    """samples/ holds only what the project generates, and is not stale."""
    from pathlib import Path

    import numpy as np
    from pxr import Usd, UsdGeom

    committed = Path(__file__).resolve().parents[2] / "samples" / "humanoid.usda"
    assert main(["--quiet", "sample", "-o", str(tmp_path)]) == 0
    meshes = []
    for path in (committed, tmp_path / "humanoid.usda"):
        stage = Usd.Stage.Open(str(path))
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Humanoid/Body"))
        meshes.append((np.array(mesh.GetPointsAttr().Get()),
                       np.array(mesh.GetFaceVertexIndicesAttr().Get())))
    assert np.array_equal(meshes[0][1], meshes[1][1])
    assert np.allclose(meshes[0][0], meshes[1][0], atol=1e-6)


def test_animate_rigs_and_retargets_in_one_go(sample_asset, tmp_path, capsys):
    need_data()
    from realdata import DATA

    output = tmp_path / "walking.usda"
    assert main(["animate", str(sample_asset), str(DATA / "motion/cmu_cgspeed/02_01_walk.bvh"),
                 "-o", str(output), "--report", str(tmp_path / "r.json")]) == 0
    assert "343 frames at 120 fps" in capsys.readouterr().out
    assert_valid_usdskel(output)
    report = json.loads((tmp_path / "r.json").read_text())
    assert len(report["rig"]["joints"]) == 19 and report["retarget"]["frames"] == 343
    assert set(report["retarget"]["foot_contacts"]) == {"LeftFoot", "RightFoot"}


def test_animate_takes_the_rig_options(sample_asset, tmp_path):
    need_data()
    from realdata import DATA

    positions = {}
    for spine in ("middle", "back"):
        report = tmp_path / f"{spine}.json"
        assert main(["--quiet", "animate", str(sample_asset),
                     str(DATA / "motion/cmu_cgspeed/02_01_walk.bvh"), "-o",
                     str(tmp_path / f"{spine}.usda"), "--spine", spine, "--weights", "rigid",
                     "--report", str(report)]) == 0
        joints = json.loads(report.read_text())["rig"]["joints"]
        positions[spine] = {j["name"]: j["position"] for j in joints}
    # the sample faces +Z: the back is -Z
    assert positions["middle"]["Spine1"][2] - positions["back"]["Spine1"][2] > 0.01


def test_retarget_without_foot_fix(sample_asset, tmp_path):
    need_data()
    from realdata import DATA

    rigged = tmp_path / "rigged.usda"
    assert main(["--quiet", "rig", str(sample_asset), "-o", str(rigged)]) == 0
    assert main(["--quiet", "retarget", str(rigged), str(DATA / "motion/makehuman/walk1.bvh"),
                 "-o", str(tmp_path / "w.usda"), "--no-foot-fix", "--report",
                 str(tmp_path / "r.json")]) == 0
    assert json.loads((tmp_path / "r.json").read_text())["foot_contacts"] == {}


def test_progress_bar_draws_on_a_terminal_only():
    import io

    from kinskel_usd.cli.progress import ProgressBar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    shown, hidden = Terminal(), io.StringIO()
    for stream in (shown, hidden):
        bar = ProgressBar(stream=stream)
        bar(2, 4, "contraction: area ratio 0.1")
        bar.close()
    assert "[############............] contraction: area ratio 0.1" in shown.getvalue()
    assert hidden.getvalue() == ""
    quiet = Terminal()
    ProgressBar(stream=quiet, enabled=False)(1, 2, "x")
    assert quiet.getvalue() == ""


def test_import_and_pose_write_reports(sample_asset, tmp_path):
    rigged = tmp_path / "rigged.usda"
    assert main(["--quiet", "rig", str(sample_asset), "-o", str(rigged)]) == 0
    assert main(["--quiet", "pose", str(rigged), "--joint", "LeftLeg", "--rotate", "X", "45",
                 "-o", str(tmp_path / "p.usda"), "--report", str(tmp_path / "p.json")]) == 0
    report = json.loads((tmp_path / "p.json").read_text())
    assert report["turns"] == [{"joint": "LeftLeg", "axis": "X", "degrees": 45.0}]
    (tmp_path / "cube.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    assert main(["--quiet", "import", str(tmp_path / "cube.obj"), "-o", str(tmp_path / "c.usda"),
                 "--report", str(tmp_path / "c.json")]) == 0
    assert json.loads((tmp_path / "c.json").read_text())["meshes"] == ["/cube/Body"]


def test_the_command_defers_numpys_unused_subpackages_until_they_are_used():
    """scipy star-imports numpy, which would run numpy.f2py and numpy.testing; in the
    command's process they stay unloaded until something uses them, and then work."""
    script = (
        "import sys\n"
        "from kinskel_usd.cli.main import _defer_numpy_extras\n"
        "_defer_numpy_extras()\n"
        "import scipy.sparse, scipy.spatial\n"
        "assert 'numpy.f2py.crackfortran' not in sys.modules\n"
        "assert 'numpy.testing._private.utils' not in sys.modules\n"
        "import numpy as np\n"
        "np.testing.assert_allclose(np.fft.fft([1.0, 1.0]).real, [2.0, 0.0])\n"
        "assert 'numpy.testing._private.utils' in sys.modules\n"
        "assert np.random.default_rng(1).integers(0, 1, 3).tolist() == [0, 0, 0]\n"
        "print(np.f2py.__name__, np.ma.masked_array([1, 2], mask=[0, 1]).sum())\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["numpy.f2py", "1"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="counts threads in /proc")
def test_the_command_starts_one_blas_thread_unless_told_otherwise():
    script = ("import os\n"
              "from kinskel_usd.cli.main import _one_blas_thread\n"
              "_one_blas_thread()\n"
              "import numpy, scipy.sparse\n"
              "print(os.environ['OPENBLAS_NUM_THREADS'], len(os.listdir('/proc/self/task')))\n")
    clean = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS",
                                                                "OMP_NUM_THREADS")}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env=clean)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1", "1"]  # the main thread alone
    told = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env={**clean, "OPENBLAS_NUM_THREADS": "2"})
    assert told.stdout.split()[0] == "2"


def test_reading_a_one_mesh_body_leaves_scipy_to_the_stages(sample_asset):
    """The rig reads its body before it starts the stages it runs beside the contraction;
    scipy.spatial (0.15-0.3 s to import) is theirs to load, not the read's (a body of one
    mesh has no seams to find)."""
    script = ("import sys, warnings\n"
              "warnings.simplefilter('ignore')\n"
              "from pxr import Usd\n"
              "from kinskel_usd.api import read_body\n"
              f"body = read_body(Usd.Stage.Open({str(sample_asset)!r}))\n"
              "print(len(body.parts), sorted(m for m in sys.modules if m.startswith('scipy.'))[:3])\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[0] == "1 []", done.stdout
