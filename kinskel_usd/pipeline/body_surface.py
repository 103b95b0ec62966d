"""The ``proxy`` stage: the surface the rig is computed on, the body's own shells (loose ones
and clothes left out) simplified when big, its defects said and mended where the rig would
misread them: triangles repeated on the same corners (a double-sided export), triangles
wound against their neighbours, a body wound inwards. The mesh itself is never changed."""
from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from ..geometry.proxy import body_proxy
from ..geometry.surface import distinct_triangles, enclosed_volume
from ..geometry.winding import consistent_winding


def proxy(surface, up, *, options, progress=None):
    """The surface the rig is computed on: the body shells (loose ones and layers worn over
    the body left out), simplified when the body has many vertices (see
    :mod:`kinskel_usd.geometry.proxy`)."""
    body = body_proxy(surface.vertices, surface.triangles, up=up, progress=progress)
    if body.loose_shells:
        warnings.warn(f"{body.loose_shells} loose shell(s) ({body.loose_area:.1%} of the surface: "
                      "bits, a floor or a base, a flat patch) follow the nearest body part")
    if body.layers:
        warnings.warn(f"{body.layers} shell(s) lie over the body ({body.layer_area:.1%} of the "
                      "surface: clothes, hair?); the body is taken without them, and they "
                      "take the weights of the body beneath")
    if body.holes:
        warnings.warn(f"the body's surface has {body.holes} hole(s); the rig goes on")
    if body.non_manifold_edges:
        warnings.warn(f"the body's surface has {body.non_manifold_edges} non-manifold edge(s); "
                      "the rig goes on")
    if body.repeated_triangles:
        warnings.warn(f"{body.repeated_triangles} triangle(s) repeat others on the same corners "
                      "(a double-sided export's back faces?); each counted once")
    # triangles wound against their neighbours wound as theirs are, on the proxy (whose
    # decimation keeps the winding), and on the full surface only where the proxy has any
    triangles, flipped = consistent_winding(body.triangles)
    # a proxy's full surface (its own triangles) is mended the same way, where it needs it
    # (the body shells alone, where some were left out: those already taken once each)
    full = body.full_body
    if full is None and body.carried and body.repeated_triangles:
        full = distinct_triangles(surface.triangles)[0]
    if flipped.any():
        warnings.warn(f"{flipped.mean():.1%} of the body's triangles are wound against their "
                      "neighbours (a part mirrored without its faces turned?); rigged as if "
                      "wound as those are, the mesh left as it is")
        if body.carried:
            full = consistent_winding(surface.triangles if full is None else full)[0]
    # faces wound inwards (a flipped mesh, a mirror exported wrong) turned outwards: measured
    # on the proxy's body shells (a floor disc's cone would outweigh the body); holes leave
    # the sign as it is
    turned = enclosed_volume(body.vertices, triangles) < 0
    if turned:
        warnings.warn("the body's faces point into it (their winding encloses a negative "
                      "volume); rigged as if turned outwards, the mesh left as it is")
        triangles = triangles[:, ::-1].copy()
        full = None if full is None else full[:, ::-1].copy()
    if not body.carried:  # the same vertices
        changed = turned or flipped.any() or body.repeated_triangles
        return replace(surface, triangles=triangles, turned=bool(turned)) if changed else surface
    return replace(surface, vertices=body.vertices, triangles=triangles,
                   point_vertex=np.zeros(0, dtype=np.int64), carried=True, turned=bool(turned),
                   full_triangles=full, worn_triangles=body.worn)
