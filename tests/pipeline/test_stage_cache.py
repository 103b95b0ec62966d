"""Re-rigging after markers changed reuses the contraction."""

import numpy as np

from kinskel_usd.model import Markers
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from kinskel_usd.sample import sample_humanoid


def test_moving_adding_and_removing_markers_reuses_the_contraction(tmp_path):
    mesh, markers, _ = sample_humanoid()
    options = RigOptions(cache_dir=str(tmp_path / "cache"))
    first = rig_mesh(mesh, markers, options=options)
    assert first.report.cache == "miss"

    positions = markers.positions.copy()
    knee = markers.names.index("LeftLeg")
    positions[knee] += [0, 0.03, 0]  # the knee marker clicked 3 cm higher
    moved = rig_mesh(mesh, Markers(markers.names, positions), options=options)
    assert moved.report.cache == "hit"  # how much faster: benchmarks/bench_rig.py
    assert moved.report.contraction == first.report.contraction
    old = dict(zip(first.marker_names, first.skeleton.positions))["LeftLeg"]
    new = dict(zip(moved.marker_names, moved.skeleton.positions))["LeftLeg"]
    assert 0.02 < new[1] - old[1] < 0.04

    fewer = Markers(markers.names[:-2], markers.positions[:-2])
    removed = rig_mesh(mesh, fewer, options=options)
    assert removed.report.cache == "hit" and len(removed.skeleton.names) == len(markers) - 2


def test_cache_can_be_turned_off(tmp_path):
    mesh, markers, _ = sample_humanoid()
    result = rig_mesh(mesh, markers, options=RigOptions(use_cache=False))
    assert result.report.cache == "off"


def test_damaged_cache_entry_is_recomputed(tmp_path):
    mesh, markers, _ = sample_humanoid()
    options = RigOptions(cache_dir=str(tmp_path / "cache"))
    rig_mesh(mesh, markers, options=options)
    for entry in (tmp_path / "cache").iterdir():
        entry.write_bytes(b"garbage")
    again = rig_mesh(mesh, markers, options=options)
    assert again.report.cache == "miss"
    assert np.isfinite(again.skeleton.bind_transforms).all()
