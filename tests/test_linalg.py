"""The small dense solves of the RBF builders (sphpf.approx.linalg)."""

import numpy as np
import pytest

from sphpf.approx.linalg import dd_add, dd_div, dd_lu_factor, dd_mul


def scalar_dd_lu_factor(ah, al, piv):
    """The double-double elimination element by element in Python floats (IEEE doubles,
    the compiled kernels' operations without their vectorized loop)."""
    div, mul, add = dd_div.py_func, dd_mul.py_func, dd_add.py_func
    n = ah.shape[0]
    for k in range(n):
        p = k + int(np.argmax(np.abs(ah[k:, k])))  # the first largest, as the kernel's
        piv[k] = p
        ah[[k, p]], al[[k, p]] = ah[[p, k]], al[[p, k]]
        for i in range(k + 1, n):
            lh, ll = div(ah[i, k], al[i, k], ah[k, k], al[k, k])
            ah[i, k], al[i, k] = lh, ll
            if lh != 0.0:
                for j in range(k + 1, n):
                    ph, pl = mul(lh, ll, ah[k, j], al[k, j])
                    ah[i, j], al[i, j] = add(ah[i, j], al[i, j], -ph, -pl)


@pytest.mark.parametrize("size", [5, 23, 38])
def test_the_vectorized_double_double_lu_is_the_scalar_one_bit_for_bit(size):
    """dd_lu_factor's row updates run as contiguous (vectorized) loops: the factors and
    pivots equal the scalar elimination's bit for bit, on a near-flat Gaussian system as
    RBF-GE's (entries 1 - 0.01 r^2 + ...: what double-double is for) and a random one."""
    rng = np.random.default_rng(size)
    s = rng.uniform(-1, 1, (size, 2))
    flat = np.exp(-0.01 * ((s[:, None, :] - s[None, :, :]) ** 2).sum(axis=2))
    for matrix in (flat, rng.standard_normal((size, size))):
        ah, al = matrix.copy(), 1e-17 * rng.standard_normal((size, size))
        bh, bl = ah.copy(), al.copy()
        piv, piv_ref = np.empty(size, np.int64), np.empty(size, np.int64)
        assert dd_lu_factor(ah, al, piv)
        scalar_dd_lu_factor(bh, bl, piv_ref)
        assert np.array_equal(piv, piv_ref)
        assert np.array_equal(ah.view(np.int64), bh.view(np.int64))
        assert np.array_equal(al.view(np.int64), bl.view(np.int64))
