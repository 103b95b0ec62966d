"""Sparse symmetric positive definite systems: factor once, solve for many right-hand sides.

Contraction (one system per iteration, three right-hand sides) and bone heat (one system,
one right-hand side per bone) both solve ``A x = b`` with A sparse SPD, through
:func:`spd_factor`. The factorisation is an LDLᵀ with an approximate minimum degree
ordering (``qdldl``, the OSQP project's solver). Contraction's matrix keeps its pattern
from one iteration to the next, so :meth:`SPDFactor.refactor` reuses the ordering and the
elimination tree and only redoes the numbers.

Measured on the 13k-vertex MakeHuman body's contraction matrix (``L^T L`` plus a diagonal,
257k non-zeros): 44 ms to factor, 22-27 ms to refactor, against 63 ms for SuperLU's LU in
its symmetric mode, which redoes its ordering every time (49 ms when handed that ordering).
"""
from __future__ import annotations

import numpy as np
import qdldl
import scipy.sparse as sp


class SPDFactor:
    """A factorisation of a sparse SPD matrix; :meth:`solve` takes ``(n,)`` or ``(n, m)``."""

    def __init__(self, matrix):
        self._factor(_upper(matrix))

    def _factor(self, upper):
        self._pattern = (upper.indptr, upper.indices)
        self._ldl = qdldl.Solver(upper, upper=True)

    def refactor(self, matrix):
        """Factor ``matrix`` in place of the last one; the symbolic analysis is reused when
        its pattern is the same (otherwise it is redone). Returns self."""
        upper = _upper(matrix)
        indptr, indices = self._pattern
        if np.array_equal(upper.indptr, indptr) and np.array_equal(upper.indices, indices):
            self._ldl.update(upper, upper=True)
        else:
            self._factor(upper)
        return self

    def solve(self, rhs):
        rhs = np.asarray(rhs, dtype=np.float64)
        if rhs.ndim == 1:
            return self._ldl.solve(rhs)
        return np.column_stack([self._ldl.solve(np.ascontiguousarray(column)) for column in rhs.T])


def _upper(matrix):
    """The upper triangle, with sorted indices, as CSC: the half qdldl reads. (Taken from
    the CSC columns directly: ``scipy.sparse.triu`` goes through COO, 4.4 ms against 1.8 ms
    for the 13k body's contraction matrix.)"""
    full = sp.csc_matrix(matrix)
    full.sort_indices()
    columns = np.repeat(np.arange(full.shape[1]), np.diff(full.indptr))
    keep = full.indices <= columns
    indptr = np.concatenate([[0], np.cumsum(np.bincount(columns[keep], minlength=full.shape[1]))])
    return sp.csc_matrix((full.data[keep], full.indices[keep], indptr), shape=full.shape)


def spd_factor(matrix, previous=None):
    """Factor a sparse symmetric positive definite ``(n, n)`` matrix once; given the
    ``previous`` :class:`SPDFactor` of a matrix of the same pattern, refactor that one."""
    if previous is not None:
        return previous.refactor(matrix)
    return SPDFactor(matrix)
