"""The marker schema: registered at import, and readable by a USD without the plugin."""
import subprocess
import sys
import textwrap

import numpy as np
from pxr import Usd

import kinskel_usd.usd  # noqa: F401  (registers the schema)
from kinskel_usd.model import Markers
from kinskel_usd.usd.asset import define_markers
from kinskel_usd.usd.read import read_markers


def _stage_with_markers():
    stage = Usd.Stage.CreateInMemory()
    stage.DefinePrim("/Char", "Xform")
    markers = Markers(("LeftLeg", "mixamorig:Hips"), np.array([[1.0, 2, 3], [0, 1, 0]]))
    define_markers(stage, "/Char", markers)
    return stage, markers


def test_schema_is_registered_on_import():
    definition = Usd.SchemaRegistry().FindAppliedAPIPrimDefinition("KinskelJointMarkerAPI")
    assert definition is not None
    assert "kinskel:joint" in definition.GetPropertyNames()


def test_markers_round_trip_with_invalid_identifiers():
    stage, markers = _stage_with_markers()
    prim = stage.GetPrimAtPath("/Char/Markers/mixamorig_Hips")
    assert prim.HasAPI("KinskelJointMarkerAPI")
    found = read_markers(stage)
    assert found.names == markers.names
    assert np.allclose(found.positions, markers.positions)


def test_file_is_readable_without_the_plugin(tmp_path):
    stage, _ = _stage_with_markers()
    path = tmp_path / "markers.usda"
    stage.GetRootLayer().Export(str(path))
    script = textwrap.dedent(f"""
        from pxr import Usd
        stage = Usd.Stage.Open({str(path)!r})
        assert Usd.SchemaRegistry().FindAppliedAPIPrimDefinition("KinskelJointMarkerAPI") is None
        for prim in stage.Traverse():
            if prim.HasAttribute("kinskel:joint"):
                t = prim.GetAttribute("xformOp:translate").Get()
                print(prim.GetAttribute("kinskel:joint").Get(), tuple(t),
                      "KinskelJointMarkerAPI" in prim.GetMetadata("apiSchemas").GetAddedOrExplicitItems())
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    lines = sorted(done.stdout.split("\n")[:-1])
    assert lines == ["LeftLeg (1.0, 2.0, 3.0) True", "mixamorig:Hips (0.0, 1.0, 0.0) True"]


def test_installed_package_registers_its_schema(tmp_path):
    """Run from outside the checkout, so that the installed package (if any) is imported."""
    script = ("import kinskel_usd.usd; from pxr import Usd; print(kinskel_usd.__file__); "
              "print(Usd.SchemaRegistry().FindAppliedAPIPrimDefinition('KinskelJointMarkerAPI') "
              "is not None)")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    if "No module named 'kinskel_usd'" in done.stderr:
        import pytest

        pytest.skip("kinskel_usd is not installed in this environment")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-1] == "True", done.stdout
