"""What each verb returns: one result type per verb, from its stage form and its file form.

Every result carries ``report`` (the ``--report`` JSON as a dict) and ``warnings`` (their
messages, also raised through :mod:`warnings`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .model import Skeleton


@dataclass
class _Result:
    """What every result carries, as keywords after its own fields."""

    report: dict = field(default_factory=dict, kw_only=True)
    warnings: list = field(default_factory=list, kw_only=True)


@dataclass
class RigResult(_Result):
    """What :func:`~kinskel_usd.rig` and :func:`~kinskel_usd.rig_file` did.

    Attributes
    ----------
    skeleton : Skeleton
        Joint names, parents and bind transforms (world space).
    skel_root, skeleton_path, mesh_path : str
        Prim paths authored or bound.
    report : dict
        Joints, contraction figures, timings, warnings.
    warnings : list of str
    """

    skeleton: Skeleton
    skel_root: str
    skeleton_path: str
    mesh_path: str

    @property
    def joints(self):
        return self.report.get("joints", [])


@dataclass
class MarkersResult(_Result):
    """What :func:`~kinskel_usd.propose_markers_file` did.

    Attributes
    ----------
    markers : Markers
        All markers of the output: the person's and the proposed (``sources`` ``"auto"``).
    report : dict
        Every marker with its position, source and confidence; time; warnings.
    warnings : list of str
    """

    markers: object

    @property
    def proposed(self):
        """Names of the markers proposed from the mesh."""
        return [n for n, s in zip(self.markers.names, self.markers.sources) if s != "user"]


@dataclass
class RetargetResult(_Result):
    """What :func:`~kinskel_usd.retarget` and :func:`~kinskel_usd.retarget_file` did.

    Attributes
    ----------
    animation : str
        Prim path of the SkelAnimation.
    joint_map : dict
        Target joint -> source joint, as used.
    frames : int
    fps : float
    report : dict
        Map, unmapped joints, foot contacts, frames, paths.
    warnings : list of str
    """

    animation: str
    joint_map: dict
    frames: int
    fps: float


@dataclass
class AnimateResult(_Result):
    """What :func:`~kinskel_usd.animate_file` did: the rig and the retarget, and a report
    ``{"rig": ..., "retarget": ..., "input": ..., "motion": ..., "output": ...}``."""

    rig: RigResult
    retarget: RetargetResult


@dataclass
class ImportResult(_Result):
    """What :func:`~kinskel_usd.import_mesh` wrote: the mesh prims and the marker count."""

    meshes: list
    markers: int


@dataclass
class PoseResult(_Result):
    """What :func:`~kinskel_usd.pose_file` wrote: the one-frame SkelAnimation's path."""

    animation: str


@dataclass
class DemoResult(_Result):
    """What :func:`~kinskel_usd.demo` wrote: paths (``asset``, ``motion``, ``usda``,
    ``usdz``, ``report`` and ``pictures``) and the animate run."""

    paths: dict
    animate: AnimateResult
