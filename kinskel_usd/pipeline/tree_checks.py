"""What the ``tree`` stage refuses before a rig is used: a body that does not stand on the
up axis, left and right named from the viewer's side, a marker off the body that the mesh
does not link to its parent. Each is a rig that would validate and be wrong
(:class:`~kinskel_usd.errors.ImplausibleRigError`)."""
from __future__ import annotations

import numpy as np

from ..errors import ImplausibleRigError
from ..geometry.correspondence import FAR_FROM_SURFACE
from ..geometry.humanoid_tree import STANDING_TILT, crossed_sides, trunk_tilt
from ..options import axis_name


def check_standing(name, roles, positions, up):
    """A body whose trunk does not stand on the up axis (lying, upside down) is refused,
    naming the axis it does stand on."""
    tilt = trunk_tilt(roles, positions, up)
    if tilt is None or tilt[0] <= STANDING_TILT:
        return
    degrees, direction = tilt
    raise ImplausibleRigError(
        f"{name}: the body stands along {axis_name(direction)}, {degrees:.0f} degrees from "
        f"the up axis {axis_name(up)} (hips to head): lying or upside down, its joints' frames "
        f"would point the wrong way; pass --up {axis_name(direction)} (or set the stage's "
        "upAxis); nothing was written")


def check_sides(name, roles, positions, up, names):
    """Left and right named from the viewer's side (the body's left called right) are
    refused: the rig would be its mirror image, every clip played on the other side."""
    crossed, front = crossed_sides(roles, positions, up)
    if crossed:
        raise ImplausibleRigError(
            f"{name}: {', '.join(names[j] for j in crossed)} on the body's right (it faces "
            f"{axis_name(front)}, where its toes point): Left and Right are the character's own "
            "sides, not the viewer's; swap those markers' names; nothing was written")


#: A joint's part of the mesh farther than this share of the mesh's size from its named
#: parent's is no neighbour's (measured: RobotExpressive's foot, a part of its own under the
#: shin, 0.11; a hand marker left at the origin, between the feet, 0.35).
FAR_LINK = 0.2


def check_near_its_parent(name, surface, markers, placement, child, parent, gap):
    """A link the mesh disagrees with (its joints' parts of the mesh ``gap`` apart, a share
    of the mesh's size), one of whose markers also lies off the body (a locator left at the
    origin), is refused naming that marker: two signs say its joint is not on the body."""
    from scipy.spatial import cKDTree

    size = float(np.linalg.norm(np.ptp(surface.vertices, axis=0)))
    if gap <= FAR_LINK * size:
        return
    for j in (child, parent):
        if placement.methods[j] == "inside":  # under the skin, where it was put
            continue
        off = float(cKDTree(surface.vertices).query(surface.to_normalised(markers.positions[j]))[0])
        if off > FAR_FROM_SURFACE * size:
            other = markers.names[parent if j == child else child]
            raise ImplausibleRigError(
                f"{name}: marker {markers.names[j]!r} lies {off / size:.2g} of the mesh's size "
                f"off its surface, and the part of the mesh its joint takes is {gap / size:.2g} "
                f"of it from that of {other!r}: put the marker on the body over its joint; "
                "nothing was written")
