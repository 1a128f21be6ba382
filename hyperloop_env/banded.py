"""Compiled banded and dense solves of the time step (Numba).

Banded storage (half-bandwidth u = 3): symmetric matrices in diagonal storage
``bd[u + k, i] = A[i, i + k]`` (shape (2u + 1, n)); the effective matrix as its ``L D L^T``
factor, ``ft[j, u + i - j] = L[j, i]`` (row ``j`` contiguous) with ``1 / D[j]`` in column u
(built by :meth:`hyperloop_env.tube.Tube.effective_factor`). The pod's small dense effective
matrix is solved from its Cholesky factor.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Options of every compiled function of the package: cached on disk, strict IEEE arithmetic
#: (so runs are bit-for-bit reproducible), GIL released.
NJIT_OPTIONS = {"cache": True, "fastmath": False, "nogil": True}

#: :data:`NJIT_OPTIONS` with NumPy's error model, for the electromagnet's kernels, whose loops
#: over the bogies must vectorise: a division by zero gives inf or nan instead of Python's
#: checked ``ZeroDivisionError`` branch, which stops LLVM's loop vectoriser. The arithmetic is
#: the same IEEE arithmetic, so results are bit for bit those of :data:`NJIT_OPTIONS` (no
#: division in these kernels can meet a zero: gaps are clamped positive, c, R, h > 0). Not
#: used for the ``Hyperloop-v0`` kernels: there it made the env step about 12 % slower.
VECTOR_NJIT_OPTIONS = {**NJIT_OPTIONS, "error_model": "numpy"}


@njit(**NJIT_OPTIONS)
def band_matvec2(
    bd1: np.ndarray, x1: np.ndarray, bd2: np.ndarray, x2: np.ndarray, out: np.ndarray
) -> None:
    """``out = A1 @ x1 + A2 @ x2`` for banded matrices in diagonal storage, in one pass.

    ``bd[u + k, i] = A[i, i + k]``, shape (2u + 1, n), zero where ``i + k`` falls outside the
    matrix. The inner loops run along a diagonal: contiguous and independent across rows.
    """
    w, n = bd1.shape
    u = (w - 1) // 2
    for i in range(n):
        out[i] = bd1[u, i] * x1[i] + bd2[u, i] * x2[i]
    for k in range(1, u + 1):
        up1 = bd1[u + k]
        dn1 = bd1[u - k]
        up2 = bd2[u + k]
        dn2 = bd2[u - k]
        for i in range(n - k):
            out[i] += up1[i] * x1[i + k] + up2[i] * x2[i + k]
        for i in range(k, n):
            out[i] += dn1[i] * x1[i - k] + dn2[i] * x2[i - k]


@njit(**NJIT_OPTIONS)
def band_ldl_solve(ft: np.ndarray, b: np.ndarray) -> None:
    """Solve ``K x = b`` in place from the banded ``L D L^T`` factor of half-bandwidth 3.

    ``ft[j, 3 + i - j] = L[j, i]`` for ``j - 3 <= i < j`` (unit lower factor, row ``j``
    contiguous) and ``ft[j, 3] = 1 / D[j]`` (set by
    :meth:`hyperloop_env.tube.Tube.effective_factor`). With a unit diagonal the dependency
    on the previous row is one multiply-add, which is what bounds this sequential loop.
    """
    n = b.shape[0]
    y1 = 0.0
    y2 = 0.0
    y3 = 0.0  # y[j-1], y[j-2], y[j-3]
    for j in range(n):  # L y = b
        r = ft[j]
        yj = (b[j] - r[0] * y3 - r[1] * y2) - r[2] * y1
        b[j] = yj
        y3 = y2
        y2 = y1
        y1 = yj
    for j in range(n):  # D z = y
        b[j] *= ft[j, 3]
    x1 = 0.0
    x2 = 0.0
    x3 = 0.0  # x[i+1], x[i+2], x[i+3]
    for i in range(n - 1, -1, -1):  # L^T x = z
        c1 = ft[i + 1, 2] if i + 1 < n else 0.0
        c2 = ft[i + 2, 1] if i + 2 < n else 0.0
        c3 = ft[i + 3, 0] if i + 3 < n else 0.0
        xi = (b[i] - c3 * x3 - c2 * x2) - c1 * x1
        b[i] = xi
        x3 = x2
        x2 = x1
        x1 = xi


@njit(**NJIT_OPTIONS)
def dense_cho_solve(lo: np.ndarray, b: np.ndarray) -> None:
    """Solve ``L L^T x = b`` in place for a dense lower Cholesky factor ``lo``."""
    n = b.shape[0]
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= lo[i, j] * b[j]
        b[i] = acc / lo[i, i]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= lo[j, i] * b[j]
        b[i] = acc / lo[i, i]
