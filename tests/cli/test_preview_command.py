"""Pictures: the joints are drawn, inside the image, on the mesh."""
import numpy as np
import pytest

pytest.importorskip("matplotlib")
from matplotlib.image import imread  # noqa: E402

from kinskel_usd.cli.main import main  # noqa: E402
from kinskel_usd.drawing import JOINT, MESH_DARK, MESH_LIGHT  # noqa: E402


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pictures")
    assert main(["--quiet", "demo", "-o", str(folder)]) == 0
    return folder


def _near(image, x, y, colour, radius=2, tolerance=0.08):
    patch = image[max(int(y) - radius, 0):int(y) + radius + 1, max(int(x) - radius, 0):int(x) + radius + 1, :3]
    return (np.abs(patch - np.array(colour)).max(axis=2) < tolerance).any()


def test_still_shows_every_joint_inside_the_image_and_on_the_mesh(demo):
    from kinskel_usd.preview import preview_file

    still, bare = demo / "still.png", demo / "bare.png"
    pixels = preview_file(demo / "demo.usda", still)
    image = imread(still)
    height, width = image.shape[:2]
    assert len(pixels["front"]) == 19
    for view, points in pixels.items():
        assert (points[:, 0] > 0).all() and (points[:, 0] < width).all(), view
        assert (points[:, 1] > 0).all() and (points[:, 1] < height).all(), view
        for x, y in points:
            assert _near(image, x, y, JOINT), (view, x, y)
    # the same picture without the skeleton: under every joint dot is the mesh's grey
    from kinskel_usd import drawing
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(demo / "demo.usda"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Humanoid/Body"))
    from kinskel_usd.geometry.surface import triangulate

    triangles, _ = triangulate(np.array(mesh.GetFaceVertexCountsAttr().Get()),
                               np.array(mesh.GetFaceVertexIndicesAttr().Get()))
    points3d = np.array(mesh.GetPointsAttr().Get(), float)
    from kinskel_usd.usd.read import find_skeleton, read_skeleton

    skeleton = read_skeleton(find_skeleton(stage))
    plain = drawing.skeleton_picture(bare, points3d, triangles, skeleton.positions, skeleton.parents,
                                     skeleton.names, up=[0, 1, 0], front=[0, 0, 1], skeleton=False,
                                     title="/Humanoid/Body")
    image = imread(bare)
    greys = image[..., :3]
    for view in ("front", "side"):
        for x, y in plain[view]:
            pixel = greys[int(round(y)), int(round(x))]
            assert np.all(pixel <= MESH_LIGHT + 0.02) and np.all(pixel >= MESH_DARK - 0.02), (view, pixel)


def test_motion_sheet_gif_and_contraction_pictures(demo):
    for arguments, name in ((["--frames", "6"], "sheet.png"), (["--gif", "--frames", "4"], "walk.gif")):
        assert main(["--quiet", "preview", str(demo / "demo.usda"), "-o", str(demo / name)] + arguments) == 0
        assert (demo / name).stat().st_size > 5000
    assert main(["--quiet", "preview", str(demo / "humanoid.usda"), "-o",
                 str(demo / "contraction.png"), "--contraction"]) == 0
    image = imread(demo / "contraction.png")[..., :3]
    assert (image.min(axis=2) < 0.9).mean() > 0.01  # something is drawn


def test_preview_of_an_unrigged_file_shows_its_markers(demo):
    from kinskel_usd.preview import preview_file

    pixels = preview_file(demo / "humanoid.usda", demo / "markers.png")
    assert len(pixels["front"]) == 19
