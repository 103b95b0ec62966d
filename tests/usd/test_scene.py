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
    for body in ("/Character/Leg", "/Character/KneePad"):
        scene = scene_of(stage, mesh=body)
        assert scene["mesh"] == body
        assert scene["joints"] == [j.split("/")[-1] for j in JOINTS]
        assert scene["parents"] == [-1, 0, 1] and len(scene["frames"]) == FRAMES
        others = {other["mesh"]: other for other in scene["others"]}
        assert set(others) == {"/Character/Leg", "/Character/KneePad", "/Character/Stand"} - {body}
        for drawn in [scene] + [o for o in scene["others"] if len(o["indices"])]:
            influences = 4 if drawn["mesh"].endswith("Leg") else 1  # the leg's heaviest 4 of 6
            assert np.array(drawn["indices"]).shape == (len(drawn["points"]), influences)
            for frame in range(FRAMES):
                expected = _skinned_by_usdskel(stage, drawn["mesh"], frame + 1)
                got = _skinned_as_the_page_does({**scene, **drawn}, frame)
                assert np.abs(got - expected).max() < 1e-3, (drawn["mesh"], frame)
        stand = others["/Character/Stand"]  # bound to nothing: where it stands
        assert not len(stand["indices"]) and np.allclose(np.array(stand["points"]).min(axis=0), [-15, -15, -3])


def test_the_body_is_the_largest_closed_mesh_wherever_it_stands_in_the_stage(tmp_path):
    from kinskel_usd.usd.read import choose_mesh

    stage = Usd.Stage.Open(str(write_foreign_usdskel(tmp_path / "foreign.usda")))
    assert str(choose_mesh(stage)[0].GetPath()) == "/Character/Leg"  # volumes over 1 (cm)
    small = Usd.Stage.CreateInMemory()  # volumes under 1, the body last
    for name, size in (("Eye", 0.02), ("Ring", 0.05), ("Body", 0.5)):
        mesh = UsdGeom.Mesh.Define(small, f"/C/{name}")  # a closed cube of side ``size``
        corners = np.array([[x, y, z] for x in (0, size) for y in (0, size) for z in (0, size)])
        mesh.CreatePointsAttr(corners.tolist())
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        mesh.CreateFaceVertexCountsAttr([4] * 6)
        mesh.CreateFaceVertexIndicesAttr([i for q in quads for i in q])
    assert str(choose_mesh(small)[0].GetPath()) == "/C/Body"
