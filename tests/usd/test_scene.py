"""What the viewer draws equals what UsdSkel computes, on a file kinskel did not write."""
import numpy as np
from pxr import Usd, UsdGeom, UsdSkel

from foreign_usdskel import FRAMES, JOINTS, write_foreign_usdskel
from kinskel_usd.usd.scene import scene_of


def _skinned_by_usdskel(stage, mesh_path, time):
    """UsdSkel's own skinned points of a mesh, in world space (skeleton space placed by
    the skeleton's transform)."""
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/Character"))
    cache.Populate(root, Usd.PrimDefaultPredicate)
    binding = cache.ComputeSkelBindings(root, Usd.PrimDefaultPredicate)[0]
    query = cache.GetSkelQuery(binding.GetSkeleton())
    transforms = query.ComputeSkinningTransforms(time)
    to_world = np.array(UsdGeom.Xformable(binding.GetSkeleton()).ComputeLocalToWorldTransform(time))
    for target in binding.GetSkinningTargets():
        if target.GetPrim().GetPath() == mesh_path:
            points = UsdGeom.Mesh(target.GetPrim()).GetPointsAttr().Get(time)
            assert target.ComputeSkinnedPoints(transforms, points, time)
            homogeneous = np.c_[np.array(points, dtype=np.float64), np.ones(len(points))]
            return (homogeneous @ to_world)[:, :3]
    raise AssertionError(f"{mesh_path} is not skinned")


def _skinned_as_the_page_does(scene, frame):
    """Linear blend skinning from the scene's data: bone = frame x inverse(bind)."""
    points = np.c_[np.array(scene["points"]), np.ones(len(scene["points"]))]
    bind = np.array(scene["bind"])
    pose = np.array(scene["frames"][frame]) if scene["frames"] else bind
    skin = pose @ np.linalg.inv(bind)  # column-vector matrices
    moved = np.einsum("kij,nj->nki", skin, points)[..., :3]
    indices, weights = np.array(scene["indices"]), np.array(scene["weights"])
    return np.einsum("ns,nsi->ni", weights, moved[np.arange(len(points))[:, None], indices])


def test_a_foreign_usdskel_file_is_drawn_as_usdskel_skins_it(tmp_path):
    stage = Usd.Stage.Open(str(write_foreign_usdskel(tmp_path / "foreign.usda")))
    for mesh in ("/Character/Leg", "/Character/KneePad"):
        scene = scene_of(stage, mesh=mesh)
        assert scene["joints"] == [j.split("/")[-1] for j in JOINTS]
        assert scene["parents"] == [-1, 0, 1] and len(scene["frames"]) == FRAMES
        assert np.array(scene["indices"]).shape == (len(scene["points"]), np.array(scene["indices"]).shape[1])
        for frame in range(FRAMES):
            expected = _skinned_by_usdskel(stage, mesh, frame + 1)
            got = _skinned_as_the_page_does(scene, frame)
            assert np.abs(got - expected).max() < 1e-3, (mesh, frame, np.abs(got - expected).max())
