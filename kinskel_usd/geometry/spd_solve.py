"""Sparse symmetric positive definite systems: factor once, solve for many right-hand sides.

Contraction (one system per iteration, three right-hand sides) and bone heat (one system,
one right-hand side per bone) both solve ``A x = b`` with A sparse SPD. Both go through
:func:`spd_factor`, so a faster back end (a sparse Cholesky such as CHOLMOD) plugs in at one
place; today it is SuperLU in its symmetric mode, which needs no extra package.
"""
from __future__ import annotations

import scipy.sparse as sp
import scipy.sparse.linalg as spla


class SPDFactor:
    """A factorisation of a sparse SPD matrix; :meth:`solve` takes ``(n,)`` or ``(n, m)``."""

    def __init__(self, matrix):
        # symmetric positive definite: no pivoting, a symmetric fill-reducing ordering
        self._lu = spla.splu(sp.csc_matrix(matrix), permc_spec="MMD_AT_PLUS_A",
                             diag_pivot_thresh=0.0, options={"SymmetricMode": True})

    def solve(self, rhs):
        return self._lu.solve(rhs)


def spd_factor(matrix):
    """Factor a sparse symmetric positive definite ``(n, n)`` matrix once."""
    return SPDFactor(matrix)
