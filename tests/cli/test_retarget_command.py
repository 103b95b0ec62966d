"""``kinskel retarget`` on a clip from outside CMU: written when it checks out, refused in
one line (exit 1, nothing written) when it does not, written anyway with --force."""
import pytest

from kinskel_usd.cli.main import main
from realdata import DATA, need_data
from usdcheck import assert_valid_usdskel


@pytest.fixture(scope="module")
def rigged(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rigged")
    assert main(["--quiet", "sample", "-o", str(folder)]) == 0
    assert main(["--quiet", "rig", str(folder / "humanoid.usda"), "-o", str(folder / "rigged.usda")]) == 0
    return folder / "rigged.usda"


def test_the_rigify_clip_checks_out_and_upside_down_is_refused(rigged, tmp_path, capsys):
    need_data()
    clip = DATA / "motion/rigify_reactidle/003_genuine.bvh"
    output = tmp_path / "idle.usda"
    assert main(["retarget", str(rigged), str(clip), "-o", str(output)]) == 0
    assert "918 frames at 24 fps" in capsys.readouterr().out
    assert_valid_usdskel(output)
    refused = tmp_path / "refused.usda"
    assert main(["retarget", str(rigged), str(clip), "-o", str(refused), "--source-up=-Y"]) == 1
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "head is below its feet" in error[0] and str(clip) in error[0], error
    assert not refused.exists()
    assert main(["retarget", str(rigged), str(clip), "-o", str(refused), "--source-up=-Y",
                 "--force"]) == 0
    assert "written anyway" in capsys.readouterr().err
    assert_valid_usdskel(refused)


def test_a_clip_with_no_legs_is_bad_input(rigged, tmp_path, capsys):
    from bvh_fixtures import bvh_text

    text, _ = bvh_text(frames=10)
    (tmp_path / "arm.bvh").write_text(text)
    assert main(["retarget", str(rigged), str(tmp_path / "arm.bvh"), "-o", str(tmp_path / "o.usda")]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "no legs" in error[0]
    assert not (tmp_path / "o.usda").exists()
