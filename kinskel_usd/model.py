"""Plain data that flows between the readers, the geometry core and the writers.

Conventions, written down once for the whole package:

- points and positions are ``(n, 3) float64`` arrays in the input's own units;
- joints are ordered parents before children, ``parents[j]`` is ``-1`` for the root;
- transforms are ``(..., 4, 4)`` float64 matrices for column vectors
  (translation in the last column); only ``kinskel_usd.usd`` transposes them for USD;
- skin weights are ``(n, k)`` joint indices plus ``(n, k)`` weights, sorted by
  decreasing weight, rows summing to 1.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import BadInputError
from .skeleton_tree import checked_parents, local_from_world


def _points(name, value):
    array = np.array(value, dtype=np.float64, copy=True)
    if array.ndim != 2 or array.shape[1] != 3:
        raise BadInputError(f"{name}: expected an (n, 3) array, got shape {array.shape}")
    if not np.isfinite(array).all():
        bad = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
        raise BadInputError(f"{name}: point {bad} is not finite ({array[bad].tolist()})")
    return array


@dataclass(frozen=True)
class PolygonMesh:
    """A polygon mesh as a file or a USD ``Mesh`` holds it.

    Attributes
    ----------
    points : (n, 3) float64 ndarray
    face_counts : (f,) int64 ndarray
        Number of corners of each face.
    face_indices : (sum(face_counts),) int64 ndarray
        Point index of every face corner, face after face.
    name : str
        Where the mesh came from (a file or a prim path), used in messages.
    """

    points: np.ndarray
    face_counts: np.ndarray
    face_indices: np.ndarray
    name: str = "mesh"

    def __post_init__(self):
        points = _points(f"{self.name}: points", self.points)
        counts = np.asarray(self.face_counts, dtype=np.int64).ravel()
        indices = np.asarray(self.face_indices, dtype=np.int64).ravel()
        if len(counts) == 0:
            raise BadInputError(f"{self.name}: the mesh has no faces")
        if (counts < 3).any():
            raise BadInputError(f"{self.name}: face {int(np.argmax(counts < 3))} has fewer than 3 corners")
        if counts.sum() != len(indices):
            raise BadInputError(
                f"{self.name}: faceVertexCounts add up to {int(counts.sum())} corners "
                f"but faceVertexIndices has {len(indices)}")
        if len(indices) and (indices.min() < 0 or indices.max() >= len(points)):
            raise BadInputError(f"{self.name}: a face index is outside 0..{len(points) - 1}")
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "face_counts", counts)
        object.__setattr__(self, "face_indices", indices)


#: Who placed a marker (:attr:`Markers.sources`).
USER, AUTO = "user", "auto"

#: Fewest markers that make a skeleton (one bone).
MIN_MARKERS = 2


@dataclass(frozen=True)
class Markers:
    """Joint markers: surface points a person clicked, one per joint.

    Attributes
    ----------
    names : tuple of str
        Joint names, unique.
    positions : (k, 3) float64 ndarray
        Marker positions in the same space as the mesh points.
    sources : tuple of str
        Who placed each marker: ``"user"`` (a person, the default) or ``"auto"`` (proposed
        from the mesh).
    confidence : (k,) float64 ndarray
        How sure the proposal is, in [0, 1]; 1 for a person's markers (the default).
    """

    names: tuple
    positions: np.ndarray
    sources: tuple = None
    confidence: np.ndarray = None

    def __post_init__(self):
        names = tuple(str(n) for n in self.names)
        positions = _points("markers", self.positions) if len(names) else np.zeros((0, 3))
        if len(names) != len(positions):
            raise BadInputError(f"markers: {len(names)} names but {len(positions)} positions")
        sources = tuple(USER for _ in names) if self.sources is None else tuple(map(str, self.sources))
        if len(sources) != len(names) or not set(sources) <= {USER, AUTO}:
            raise BadInputError(f"markers: sources must be {USER!r} or {AUTO!r}, one per marker")
        confidence = (np.ones(len(names)) if self.confidence is None
                      else np.asarray(self.confidence, dtype=np.float64).ravel())
        if len(confidence) != len(names) or not ((confidence >= 0) & (confidence <= 1)).all():
            raise BadInputError("markers: confidences must be in [0, 1], one per marker")
        object.__setattr__(self, "sources", sources)
        object.__setattr__(self, "confidence", confidence)
        seen = set()
        for name in names:
            if not name:
                raise BadInputError("markers: a marker has an empty joint name")
            if name in seen:
                raise BadInputError(f"markers: joint {name!r} is marked twice")
            seen.add(name)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "positions", positions)

    def __len__(self):
        return len(self.names)


@dataclass(frozen=True)
class Skeleton:
    """A joint hierarchy in its bind pose.

    Attributes
    ----------
    names : tuple of str
        Joint names, parents before children.
    parents : (k,) int64 ndarray
        Parent index of each joint, -1 for the root.
    bind_transforms : (k, 4, 4) float64 ndarray
        Joint-to-world matrices at bind time (orthonormal, det +1).
    """

    names: tuple
    parents: np.ndarray
    bind_transforms: np.ndarray

    def __post_init__(self):
        names = tuple(str(n) for n in self.names)
        if not names:
            raise BadInputError("skeleton: no joints")
        parents = checked_parents(self.parents, len(names), name="skeleton")
        binds = np.array(self.bind_transforms, dtype=np.float64, copy=True)
        if binds.shape != (len(names), 4, 4):
            raise BadInputError(f"skeleton: bind transforms must be ({len(names)}, 4, 4), "
                                f"got {binds.shape}")
        if not np.isfinite(binds).all():
            raise BadInputError("skeleton: a bind transform is not finite")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "bind_transforms", binds)

    @property
    def positions(self):
        return self.bind_transforms[:, :3, 3]

    def local_transforms(self):
        """Joint-to-parent matrices of the bind pose, ``(k, 4, 4)``."""
        return local_from_world(self.bind_transforms, self.parents)


@dataclass(frozen=True)
class SkinWeights:
    """Joint influences per point: ``indices`` and ``weights``, both ``(n, k)``.

    Indices are joint indices (``>= 0``); weights are finite and ``>= 0``.
    """

    indices: np.ndarray
    weights: np.ndarray

    def __post_init__(self):
        indices = np.asarray(self.indices)
        weights = np.asarray(self.weights, dtype=np.float64)
        if indices.ndim != 2 or indices.shape != weights.shape:
            raise BadInputError(f"skin weights: indices {indices.shape} and weights "
                                f"{weights.shape} must both be (points, influences)")
        if indices.size and not np.issubdtype(indices.dtype, np.integer):
            raise BadInputError(f"skin weights: indices must be integers, got {indices.dtype}")
        if indices.size and indices.min() < 0:
            raise BadInputError("skin weights: a joint index is negative")
        if not np.isfinite(weights).all() or (weights < 0).any():
            raise BadInputError("skin weights: a weight is negative or not finite")
        object.__setattr__(self, "indices", indices.astype(np.int64))
        object.__setattr__(self, "weights", weights)


@dataclass
class RigReport:
    """What a rig run did and measured, as plain data that becomes the report JSON."""

    mesh: str = ""
    joints: list = field(default_factory=list)
    contraction: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    cache: str = "miss"
    #: Peak memory of the processes that ran the rig beside this one (MiB, by role).
    memory_mib: dict = field(default_factory=dict)

    def as_dict(self):
        done = {
            "mesh": self.mesh,
            "joints": self.joints,
            "contraction": self.contraction,
            "cache": self.cache,
            "timings_s": {k: round(v, 4) for k, v in self.timings.items()},
            "warnings": self.warnings,
        }
        if self.memory_mib:
            done["peak_memory_mib"] = dict(self.memory_mib)
        return done


@dataclass(frozen=True)
class MeshRig:
    """What :func:`~kinskel_usd.pipeline.rig.rig_mesh` returns (plain data: the USD side
    takes it without importing the stages).

    Attributes
    ----------
    skeleton : Skeleton
        Joint names are the markers' names made valid, unique USD identifiers.
    marker_names : tuple of str
        The markers' own names, in skeleton order.
    weights : SkinWeights
        Per input point.
    report : RigReport
    surface : Surface
        The cleaned body surface the weights were computed on (normalised units).
    surface_weights : SkinWeights
        Per surface vertex, joints in skeleton order.
    markers : Markers
        The markers the rig was made from: the given ones and any proposed.
    """

    skeleton: Skeleton
    marker_names: tuple
    weights: SkinWeights
    report: RigReport
    surface: object = None
    surface_weights: SkinWeights = None
    markers: Markers = None

    def carried_weights(self, points, max_influences=4, *, faces=None):
        """Weights for other points (clothes, eyes, hair cards), from the closest point of
        the body's surface (see :func:`~kinskel_usd.geometry.skinning.carried_weights`).

        Parameters
        ----------
        points : (n, 3) float64 ndarray
            In the same space and units as the body mesh.
        faces : (face_counts, face_indices), optional
            The points' own polygons (another mesh's): each of its separate parts that
            holds no joint and does not lie along the skin then follows the joint that
            holds it, where the body comes nearest (a sword, a staff, a shield: see
            :mod:`~kinskel_usd.geometry.props`); points that coincide (split at a UV seam)
            are one.
        """
        from .geometry.props import HoldingBody
        from .geometry.skinning import carried_weights, parts_follow_one_bone

        points = np.asarray(points, dtype=np.float64)
        where, vertex, triangles = points, None, None
        if faces is not None and len(faces[1]):
            from .geometry.surface import prepare_surface

            try:
                own = prepare_surface(points, *faces)
            except BadInputError:  # no area to tell parts by (a placeholder): points alone
                own = None
            if own is not None:
                where, vertex = own.vertices * own.scale + own.centre, own.point_vertex
                triangles = own.triangles
        indices, weights = carried_weights(
            self.surface.vertices, self.surface.triangles, self.surface_weights.indices,
            self.surface_weights.weights, self.surface.to_normalised(where),
            len(self.skeleton.names), max_influences=max_influences)
        if vertex is not None:
            body = HoldingBody(self.surface.to_input_units(self.surface.vertices),
                               self.surface_weights.indices, self.surface_weights.weights,
                               len(self.skeleton.names))
            indices, weights = parts_follow_one_bone(where, triangles, indices, weights,
                                                     self.skeleton.bind_transforms, apart=True,
                                                     body=body)
            indices, weights = indices[vertex], weights[vertex]
        return SkinWeights(indices, weights)
