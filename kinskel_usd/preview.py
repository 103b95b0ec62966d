"""Pictures of USD files: what ``kinskel preview`` reads from a stage, drawn by
:mod:`kinskel_usd.drawing` (which only knows arrays)."""
from __future__ import annotations

from pathlib import Path

from .errors import BadInputError


def preview_file(input_path, output_path, *, mesh=None, frames=None, gif=False,
                 contraction=False, options=None):
    """Pictures of a USD file: mesh and skeleton (front and side, joints labelled), the
    motion as a contact sheet of ``frames`` frames or a GIF, or the contraction at 1, 2, 4
    and 6 iterations. Returns the joints' pixel positions per view (static pictures).
    """
    from . import drawing
    from .geometry.contraction import contract
    from .geometry.correspondence import body_axes
    from .geometry.surface import prepare_surface, triangulate
    from .usd.query import posed_frames
    from .usd.character import character_markers
    from .usd.read import choose_mesh, open_stage, read_mesh, skeleton_or_markers, up_vector
    from .usd.write import skel_root_path

    output_path = Path(output_path)
    if not output_path.parent.resolve().is_dir():
        raise BadInputError(f"{output_path}: folder {output_path.parent} does not exist")
    stage = open_stage(input_path)
    prim, _ = choose_mesh(stage, mesh, character_markers(stage, mesh).positions)
    polygons, _ = read_mesh(prim)
    triangles, _ = triangulate(polygons.face_counts, polygons.face_indices)
    up = up_vector(stage)
    names, parents, positions, skeleton = skeleton_or_markers(stage, skel_root_path(prim))
    from .naming import joint_roles

    front = body_axes(polygons.points, up, joint_roles(names), positions if len(names) else None).front
    if contraction:
        surface = prepare_surface(polygons.points, polygons.face_counts, polygons.face_indices)
        from dataclasses import replace

        from .options import ContractionOptions

        chosen = replace(options.contraction if options else ContractionOptions(), max_iterations=6,
                         volume_ratio_goal=0.0)
        result = contract(surface.vertices, surface.triangles, options=chosen, keep_iterates=True)
        stages = [("mesh", surface.vertices)] + [
            (f"iteration {k}", result.iterates[k - 1]) for k in (1, 2, 4, 6) if k <= len(result.iterates)]
        drawing.contraction_picture(output_path, [(label, surface.to_input_units(v)) for label, v in stages],
                                    surface.triangles, up=up, front=front)
        return {}
    if frames or gif:
        if skeleton is None:
            raise BadInputError(f"{input_path}: no Skeleton to animate (rig it first)")
        shots = posed_frames(stage, prim, skeleton, int(frames or (24 if gif else 8)))
        drawing.contact_sheet(output_path, shots, triangles, None, parents, up=up, front=front,
                              gif=gif or output_path.suffix.lower() == ".gif")
        return {}
    return drawing.skeleton_picture(output_path, polygons.points, triangles, positions, parents,
                                    names, up=up, front=front, skeleton=len(names) > 0,
                                    title=str(prim.GetPath()))
