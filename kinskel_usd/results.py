"""What each verb returns: one result type per verb, from its stage form and its file form.

Every result carries ``report`` (the ``--report`` JSON as a dict) and ``warnings`` (their
messages, also raised through :mod:`warnings`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .model import Skeleton


@dataclass
class RigResult:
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
    report: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    @property
    def joints(self):
        return self.report.get("joints", [])


@dataclass
class RetargetResult:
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
    report: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


@dataclass
class AnimateResult:
    """What :func:`~kinskel_usd.animate_file` did: the rig and the retarget, and a report
    ``{"rig": ..., "retarget": ..., "input": ..., "motion": ..., "output": ...}``."""

    rig: RigResult
    retarget: RetargetResult
    report: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


@dataclass
class ImportResult:
    """What :func:`~kinskel_usd.import_mesh` wrote: the mesh prims and the marker count."""

    meshes: list
    markers: int
    report: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


@dataclass
class PoseResult:
    """What :func:`~kinskel_usd.pose_file` wrote: the one-frame SkelAnimation's path."""

    animation: str
    report: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


@dataclass
class DemoResult:
    """What :func:`~kinskel_usd.demo` wrote: paths (``asset``, ``motion``, ``usda``,
    ``usdz``, ``report`` and ``pictures``) and the animate run."""

    paths: dict
    animate: AnimateResult
    report: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
