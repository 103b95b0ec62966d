"""Skeleton extraction by iterated Laplacian contraction (Au et al. 2008).

Each iteration solves, in the least-squares sense,

    [ W_L L ]        [   0    ]
    [  W_H  ] V'  =  [ W_H V  ]

through its normal equations ``(W_L^2 L^T L + W_H^2) V' = W_H^2 V`` (one sparse LDLᵀ, three
solves; the matrix keeps its pattern, so the ordering is found at the first iteration only).
L is the cotangent Laplacian of the current geometry, W_L grows by s_L every iteration and
``W_H,i = W_H,i^0 sqrt(A_i^0 / A_i)`` with A_i the one-ring area.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..errors import ContractionError
from ..options import ContractionOptions
from .laplacian import cotangent_laplacian, one_ring_areas
from .spd_solve import spd_factor
from .surface import enclosed_volume, is_closed

#: Contraction counts as started once the area is below this fraction of the original;
#: only then may a rising area stop it (noise on dirty meshes makes the area wobble first).
STARTED_AREA_RATIO = 0.5
#: A result whose area ratio is above this has not really contracted.
POOR_AREA_RATIO = 0.1


@dataclass(frozen=True)
class Contraction:
    """The result of :func:`contract`.

    Attributes
    ----------
    vertices : (v, 3) float64 ndarray
        Contracted positions, same units and connectivity as the input.
    iterations : int
    area_ratio : float
        Final surface area over the original.
    volume_ratio : float or None
        Final enclosed volume over the original; None for an open surface.
    stop_reason : str
    history : list of dict
        Area and volume ratio after every iteration.
    """

    vertices: np.ndarray
    iterations: int
    area_ratio: float
    volume_ratio: float | None
    stop_reason: str
    history: list = field(default_factory=list)
    iterates: tuple = ()

    @property
    def contracted(self):
        """Whether the surface really thinned out (area ratio at most 0.1)."""
        return self.area_ratio <= POOR_AREA_RATIO

    def summary(self):
        return {
            "iterations": self.iterations,
            "area_ratio": self.area_ratio,
            "volume_ratio": self.volume_ratio,
            "stop_reason": self.stop_reason,
            "contracted": self.contracted,
        }


def contract(vertices, triangles, *, options=None, progress=None, keep_iterates=False):
    """Contract a surface towards its curve skeleton.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
        In any units: the weights are scaled by the mesh's own resolution (its
        bounding-box diagonal over the square root of its mean one-ring area).
    triangles : (t, 3) int64 ndarray
    options : ContractionOptions, optional
    progress : callable(done, total, message), optional
    keep_iterates : bool
        Keep every iteration's positions in ``Contraction.iterates`` (for pictures).

    Returns
    -------
    Contraction
        Never an uncontracted mesh without saying so: ``stop_reason``, ``area_ratio`` and
        ``contracted`` tell the caller what happened.

    Raises
    ------
    ContractionError
        If a solve produced non-finite positions at the first iteration.

    References
    ----------
    O. K.-C. Au, C.-L. Tai, H.-K. Chu, D. Cohen-Or, T.-Y. Lee. Skeleton Extraction by Mesh
    Contraction. ACM TOG 27(3), 2008. Equation (1) and section 4.
    """
    options = options or ContractionOptions()
    vertices = np.array(vertices, dtype=np.float64, copy=True)
    triangles = np.asarray(triangles, dtype=np.int64)
    closed = is_closed(triangles)
    areas0 = one_ring_areas(vertices, triangles)
    area0 = areas0.sum() / 3
    volume0 = abs(enclosed_volume(vertices, triangles)) if closed else 0.0
    if volume0 <= 0:
        closed = False
    # W_L in units of the mesh's own resolution (diagonal over edge length), which makes
    # the result independent of the mesh's units
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    unit = diagonal / np.sqrt(max(areas0.mean(), 1e-300))
    contraction_weight = options.initial_contraction_weight * unit
    max_weight = options.max_contraction_weight * unit
    attraction = np.full(len(vertices), float(options.attraction_weight))
    # vertices that no triangle uses keep their place
    lonely = np.zeros(len(vertices), dtype=bool)
    lonely[np.setdiff1d(np.arange(len(vertices)), np.unique(triangles))] = True

    history, iterates = [], []
    best = (np.inf, vertices, 0)
    current = vertices
    stop_reason = f"reached {options.max_iterations} iterations"
    started = False
    stalls = 0
    factor = None
    for iteration in range(1, options.max_iterations + 1):
        laplacian = cotangent_laplacian(current, triangles, mollify=options.mollify,
                                        row_cap=options.row_cap)
        system = (contraction_weight ** 2) * (laplacian.T @ laplacian) + sp.diags(attraction ** 2)
        rhs = (attraction ** 2)[:, None] * current
        factor = spd_factor(system, factor)
        solved = factor.solve(rhs)
        if not np.isfinite(solved).all():
            if iteration == 1:
                raise ContractionError("contraction produced non-finite points at the first iteration")
            stop_reason = f"non-finite solve at iteration {iteration}; kept the best iterate"
            break
        solved[lonely] = current[lonely]
        if keep_iterates:
            iterates.append(solved)
        rings = one_ring_areas(solved, triangles)
        area_ratio = rings.sum() / 3 / area0
        volume_ratio = abs(enclosed_volume(solved, triangles)) / volume0 if closed else None
        history.append({"iteration": iteration, "area_ratio": float(area_ratio),
                        "volume_ratio": None if volume_ratio is None else float(volume_ratio)})
        if progress:
            progress(iteration, options.max_iterations, f"contraction: area ratio {area_ratio:.3g}")
        previous_area = history[-2]["area_ratio"] if len(history) > 1 else 1.0
        if area_ratio < best[0]:
            best = (area_ratio, solved, iteration)
        if started and area_ratio > previous_area * 1.1:
            stop_reason = f"area grew at iteration {iteration}; kept iteration {best[2]}"
            break
        started = started or area_ratio < STARTED_AREA_RATIO
        current = solved
        if closed and volume_ratio < options.volume_ratio_goal:
            stop_reason = f"volume ratio below {options.volume_ratio_goal:g}"
            break
        if not closed and area_ratio < options.volume_ratio_goal * 100:
            stop_reason = f"area ratio below {options.volume_ratio_goal * 100:g} (open surface)"
            break
        stalls = stalls + 1 if started and area_ratio > previous_area * 0.99 else 0
        if stalls >= 2:
            stop_reason = f"area stopped shrinking at iteration {iteration}"
            break
        attraction = options.attraction_weight * np.sqrt(areas0 / np.maximum(rings, 1e-300))
        attraction = np.minimum(attraction, options.max_attraction_weight)
        contraction_weight = min(contraction_weight * options.contraction_growth, max_weight)
    area_ratio, result, kept = best
    final = next(h for h in history if h["iteration"] == kept) if kept else {"volume_ratio": 1.0}
    return Contraction(result, kept, float(area_ratio), final["volume_ratio"], stop_reason, history,
                       tuple(iterates))

