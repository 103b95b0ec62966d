"""The one runner: stages in order, timing, warnings, progress, caching; swapped and added stages."""
import warnings
from dataclasses import dataclass, replace

import numpy as np
import pytest

from kinskel_usd.errors import KinskelError
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import RIG_STAGES, rig_mesh
from kinskel_usd.pipeline.runner import Stage, insert_stage, replace_stage, run_stages
from kinskel_usd.pipeline.stage_cache import StageCache
from kinskel_usd.sample import sample_humanoid


@dataclass(frozen=True)
class Sum:
    total: np.ndarray
    terms: tuple
    note: str = ""


@dataclass(frozen=True)
class Settings:
    scale: float = 2.0
    label: str = "x"


CALLS = []


def add(a, b, *, options):
    CALLS.append("add")
    warnings.warn("adding")
    return Sum(a + b, (a, b), options.label)


def scaled(total, *, options, progress=None):
    CALLS.append("scaled")
    for k in range(3):
        if progress:
            progress(k + 1, 3, f"step {k + 1}")
    return total.total * options.scale


STAGES = (Stage("add", add, ("a", "b")),
          Stage("scaled", scaled, ("add",), option_fields=("scale",), cached=True,
                reports_progress=True))


def test_stages_run_in_order_with_times_warnings_and_one_progress_bar(tmp_path):
    seen = []
    with pytest.warns(UserWarning, match="adding"):  # raised again for the caller
        run = run_stages(STAGES, {"a": np.ones(3), "b": np.arange(3.0)}, options=Settings(),
                         progress=lambda done, total, message: seen.append((done / total, message)))
    assert np.allclose(run["scaled"], [2, 4, 6]) and run["add"].note == "x"
    assert list(run.timings) == ["add", "scaled"] and all(t >= 0 for t in run.timings.values())
    assert run.warnings == ("adding",) and run.records[0].warnings == ("adding",)
    assert run.cache("scaled") == "off" and run.cache("add") is None
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and fractions[0] == 0 and fractions[-1] == 1
    assert ("step 2" in [m for _, m in seen]) and 0.5 < dict((m, f) for f, m in seen)["step 2"] < 1


@pytest.mark.filterwarnings("ignore:adding")
def test_a_cached_stage_is_keyed_on_its_inputs_and_its_option_fields(tmp_path):
    cache = StageCache(tmp_path)
    inputs = {"a": np.ones(3), "b": np.arange(3.0)}
    CALLS.clear()
    first = run_stages(STAGES, inputs, options=Settings(), cache=cache)
    again = run_stages(STAGES, inputs, options=Settings(label="other"), cache=cache)
    assert (first.cache("scaled"), again.cache("scaled")) == ("miss", "hit")
    assert CALLS == ["add", "scaled", "add"]  # a field it does not read keeps the entry
    assert np.array_equal(first["scaled"], again["scaled"])
    assert run_stages(STAGES, inputs, options=Settings(scale=3.0), cache=cache).cache("scaled") == "miss"
    moved = {"a": np.ones(3), "b": np.arange(3.0) + 1}
    assert run_stages(STAGES, moved, options=Settings(), cache=cache).cache("scaled") == "miss"


@pytest.mark.filterwarnings("ignore:adding")
def test_a_result_cached_by_other_code_is_not_reused(tmp_path, monkeypatch):
    """An upgrade, or an edit of the geometry or of the stages, keys the cache anew."""
    from kinskel_usd.pipeline import runner

    cache = StageCache(tmp_path)
    inputs = {"a": np.ones(3), "b": np.arange(3.0)}
    assert run_stages(STAGES, inputs, options=Settings(), cache=cache).cache("scaled") == "miss"
    assert run_stages(STAGES, inputs, options=Settings(), cache=cache).cache("scaled") == "hit"
    assert len(runner.code_digest()) == 64
    monkeypatch.setattr(runner, "code_digest", lambda: "other code")
    assert run_stages(STAGES, inputs, options=Settings(), cache=cache).cache("scaled") == "miss"


def test_results_round_trip_through_the_cache_without_pickle(tmp_path):
    from kinskel_usd.geometry.contraction import Contraction

    cache = StageCache(tmp_path)
    value = Contraction(np.arange(6.0).reshape(2, 3), 3, 0.01, None, "why",
                        [{"iteration": 1, "area_ratio": 0.5, "volume_ratio": None}],
                        (np.eye(3),))
    cache.store("contract", "key", value)
    back = cache.load("contract", "key")
    assert isinstance(back, Contraction) and back.stop_reason == "why" and back.volume_ratio is None
    assert np.array_equal(back.vertices, value.vertices) and back.history == value.history
    assert isinstance(back.iterates, tuple) and np.array_equal(back.iterates[0], np.eye(3))
    (tmp_path / "contract-key.npz").write_bytes(b"damaged")
    assert cache.load("contract", "key") is None
    with pytest.raises(TypeError, match="cannot keep"):
        cache.store("add", "other", object())
    # only this package's result types are made from an entry
    cache.store("add", "foreign", Sum(np.ones(2), ()))
    assert cache.load("add", "foreign") is None


def test_a_stage_whose_input_nothing_gives_is_an_error():
    with pytest.raises(KinskelError, match="'scaled' needs add"):
        run_stages(STAGES[1:], {"a": 1}, options=Settings())


def test_the_rig_with_a_swapped_contraction_and_an_added_stage():
    mesh, markers, truth = sample_humanoid()
    options = RigOptions(use_cache=False)
    # a proxy stage: the contraction of the same surface, stopped after two iterations
    from kinskel_usd.pipeline.rig import contract

    def short_contraction(surface, *, options, progress=None):
        quick = replace(options, contraction=replace(options.contraction, max_iterations=2))
        return contract(surface, options=quick, progress=progress)

    def bone_lengths(skeleton, *, options):
        rig = skeleton.skeleton
        return np.array([np.linalg.norm(rig.positions[j] - rig.positions[p])
                         for j, p in enumerate(rig.parents) if p >= 0])

    stages = replace_stage(RIG_STAGES, "contract", run=short_contraction)
    stages = insert_stage(stages, Stage("bones", bone_lengths, ("skeleton",)), after="skeleton")
    stages = stages + (Stage("result", lambda rig, *, options: rig, ("skeleton",)),)
    with pytest.warns(UserWarning, match="contracted only to area ratio"):
        result = rig_mesh(mesh, markers, options=options, stages=stages)
    assert result.report.contraction["iterations"] <= 2
    assert list(result.report.timings) == ["intake", "proxy", "markers", "roles", "contract",
                                           "place", "tree", "frames", "heat", "weights",
                                           "carry", "skeleton", "bones", "result"]
    full = rig_mesh(mesh, markers, options=options)
    assert full.report.contraction["iterations"] > 2
    assert full.skeleton.names == result.skeleton.names
    with pytest.raises(KeyError):
        replace_stage(RIG_STAGES, "no such stage", run=short_contraction)
