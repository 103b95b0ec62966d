"""kinskel demo, the walk cycle it writes as BVH, and the README's first command."""
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from pxr import Usd

from kinskel_usd.cli.main import main
from kinskel_usd.motion.bvh import format_bvh, parse_bvh, world_transforms
from kinskel_usd.motion.walk_cycle import walk_cycle
from kinskel_usd.sample import sample_humanoid
from usdcheck import assert_valid_usdskel

ROOT = Path(__file__).resolve().parents[2]


def test_walk_cycle_round_trips_through_bvh_and_walks():
    _, _, joints = sample_humanoid()
    clip = walk_cycle(joints, frames=61, fps=30)
    again = parse_bvh(format_bvh(clip))
    assert again.names == clip.names and again.fps == 30 and again.frames == 62
    assert np.abs(again.values - clip.values).max() < 1e-6
    world = world_transforms(again)
    hips = world[1:, 0, :3, 3]
    assert hips[-1, 2] - hips[0, 2] > 1.0  # it walks forwards (+Z) over a metre
    toes = world[1:, [14, 18], 1, 3]
    assert toes.min() > -0.01 and toes.max() > 0.05  # feet on the floor, lifted in turn
    arms = world[0, 6, :3, 3] - world[0, 5, :3, 3]
    assert abs(arms[1]) < 1e-9  # frame 0 is a T-pose


def test_demo_writes_a_walking_character(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "demo.usda" in out and "usdview" in out and "Blender" in out
    assert "pictures:" in out
    for name in ("demo.usda", "demo.usdz", "humanoid.usda", "walk.bvh", "demo.json", "demo.png",
                 "demo_walk.png"):
        assert (tmp_path / name).is_file(), name
    for name in ("demo.usda", "demo.usdz"):
        assert_valid_usdskel(tmp_path / name)
    stage = Usd.Stage.Open(str(tmp_path / "demo.usda"))
    assert stage.GetTimeCodesPerSecond() == 30
    assert stage.GetEndTimeCode() - stage.GetStartTimeCode() + 1 == 121  # T-pose left out


def _readme_first_command():
    text = (ROOT / "README.md").read_text()
    commands = re.findall(r"^    (python3 -m venv .*)$", text, re.MULTILINE)
    assert len(commands) == 2, commands  # exactly two set-up commands
    return commands[0]


@pytest.mark.slow
def test_readme_first_command_works_in_a_fresh_environment(tmp_path):
    """A clean copy of the checkout, a new virtual environment, the README's command."""
    if os.environ.get("KINSKEL_SKIP_FRESH_ENV") == "1":
        pytest.skip("KINSKEL_SKIP_FRESH_ENV=1")
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if files.returncode != 0:
        pytest.skip("not a git checkout")
    copy = tmp_path / "checkout"
    for name in files.stdout.split():
        if (ROOT / name).is_file():
            (copy / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, copy / name)
    command = _readme_first_command()
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if ".venv" not in p)
    done = subprocess.run(["bash", "-c", command], cwd=copy, capture_output=True, text=True,
                          env=env, timeout=1800)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    folder = copy / "kinskel_demo"
    for name in ("demo.usda", "demo.usdz"):
        assert_valid_usdskel(folder / name)
    assert (folder / "demo.png").stat().st_size > 10000
