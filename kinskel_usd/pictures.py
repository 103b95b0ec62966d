"""Pictures of USD files: what ``kinskel preview`` draws (see :mod:`kinskel_usd.preview`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import BadInputError


def preview_file(input_path, output_path, *, mesh=None, frames=None, gif=False,
                 contraction=False, options=None):
    """Pictures of a USD file: mesh and skeleton (front and side, joints labelled), the
    motion as a contact sheet of ``frames`` frames or a GIF, or the contraction at 1, 2, 4
    and 6 iterations. Returns the joints' pixel positions per view (static pictures).
    """
    from pxr import Usd, UsdSkel

    from . import preview
    from .geometry.contraction import contract
    from .geometry.correspondence import body_axes
    from .geometry.surface import prepare_surface, triangulate
    from .usd.convert import matrix_from_usd
    from .usd.read import choose_mesh, open_stage, read_markers, read_mesh, up_vector
    from .usd.write import skinned_points

    output_path = Path(output_path)
    if not output_path.parent.resolve().is_dir():
        raise BadInputError(f"{output_path}: folder {output_path.parent} does not exist")
    stage = open_stage(input_path)
    prim, _ = choose_mesh(stage, mesh)
    polygons, _ = read_mesh(prim)
    triangles, _ = triangulate(polygons.face_counts, polygons.face_indices)
    up = up_vector(stage)
    skeletons = [p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)]
    if skeletons:
        skel = UsdSkel.Skeleton(skeletons[0])
        joints = list(skel.GetJointsAttr().Get())
        topology = UsdSkel.Topology(joints)
        parents = np.array([topology.GetParent(j) for j in range(len(joints))])
        names = [j.split("/")[-1] for j in joints]
        positions = np.array([matrix_from_usd(m)[:3, 3] for m in skel.GetBindTransformsAttr().Get()])
    else:
        found = read_markers(stage)
        names, positions, parents = list(found.names), found.positions, -np.ones(len(found), int)
    front = body_axes(polygons.points, up, names, positions if len(names) else None).front
    if contraction:
        surface = prepare_surface(polygons.points, polygons.face_counts, polygons.face_indices)
        from dataclasses import replace

        from .options import ContractionOptions

        chosen = replace(options.contraction if options else ContractionOptions(), max_iterations=6,
                         volume_ratio_goal=0.0)
        result = contract(surface.vertices, surface.triangles, options=chosen, keep_iterates=True)
        stages = [("mesh", surface.vertices)] + [
            (f"iteration {k}", result.iterates[k - 1]) for k in (1, 2, 4, 6) if k <= len(result.iterates)]
        preview.contraction_picture(output_path, [(label, surface.to_input_units(v)) for label, v in stages],
                                    surface.triangles, up=up, front=front)
        return {}
    if frames or gif:
        if not skeletons:
            raise BadInputError(f"{input_path}: no Skeleton to animate (rig it first)")
        query = UsdSkel.Cache().GetSkelQuery(skel)
        start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
        count = int(frames or (24 if gif else 8))
        times = (np.unique(np.round(np.linspace(start, end, max(count, 1)))) if end > start
                 else [start])
        root = UsdSkel.Root.Find(prim).GetPrim()
        shots = []
        for code in times:
            points = skinned_points(stage, root, Usd.TimeCode(float(code)))
            joint_world = np.array([matrix_from_usd(m)[:3, 3]
                                    for m in query.ComputeJointSkelTransforms(Usd.TimeCode(float(code)))])
            shots.append((float(code), points[:len(polygons.points)], joint_world))
        preview.contact_sheet(output_path, shots, triangles, None, parents, up=up, front=front,
                              gif=gif or output_path.suffix.lower() == ".gif")
        return {}
    return preview.skeleton_picture(output_path, polygons.points, triangles, positions, parents,
                                    names, up=up, front=front, skeleton=len(names) > 0,
                                    title=str(prim.GetPath()))
