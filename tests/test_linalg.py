"""The small dense solves of the RBF builders (sphpf.approx.linalg)."""

import numpy as np
import pytest

from sphpf.approx.linalg import dd_lu_factor, dd_lu_solve

# double-double in Python floats (IEEE doubles) with Dekker's split product, no FMA: the
# arithmetic the kernels' fused product and vectorized loops must give bit for bit


def two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def quick_two_sum(a, b):
    s = a + b
    return s, b - (s - a)


def two_prod(a, b):
    p = a * b
    c = 134217729.0 * a
    a_hi = c - (c - a)
    a_lo = a - a_hi
    c = 134217729.0 * b
    b_hi = c - (c - b)
    b_lo = b - b_hi
    return p, ((a_hi * b_hi - p) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo


def add(ah, al, bh, bl):
    s, e = two_sum(ah, bh)
    t, f = two_sum(al, bl)
    s, e = quick_two_sum(s, e + t)
    return quick_two_sum(s, e + f)


def mul(ah, al, bh, bl):
    p, e = two_prod(ah, bh)
    return quick_two_sum(p, e + (ah * bl + al * bh))


def div(ah, al, bh, bl):
    q1 = ah / bh
    rh, rl = add(ah, al, *(-v for v in mul(q1, 0.0, bh, bl)))
    q2 = rh / bh
    rh, rl = add(rh, rl, *(-v for v in mul(q2, 0.0, bh, bl)))
    q3 = rh / bh
    q1, q2 = quick_two_sum(q1, q2)
    return add(q1, q2, q3, 0.0)


def scalar_dd_lu_factor(ah, al, piv):
    """The double-double elimination element by element, one column of b after another."""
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


def scalar_dd_lu_solve(ah, al, piv, bh, bl):
    n = ah.shape[0]
    for k in range(n):
        bh[[k, piv[k]]], bl[[k, piv[k]]] = bh[[piv[k], k]], bl[[piv[k], k]]
    for c in range(bh.shape[1]):
        for i in range(1, n):
            sh, sl = bh[i, c], bl[i, c]
            for j in range(i):
                sh, sl = add(sh, sl, *(-v for v in mul(ah[i, j], al[i, j], bh[j, c], bl[j, c])))
            bh[i, c], bl[i, c] = sh, sl
        for i in range(n - 1, -1, -1):
            sh, sl = bh[i, c], bl[i, c]
            for j in range(i + 1, n):
                sh, sl = add(sh, sl, *(-v for v in mul(ah[i, j], al[i, j], bh[j, c], bl[j, c])))
            bh[i, c], bl[i, c] = div(sh, sl, ah[i, i], al[i, i])


def same_bits(a, b):
    return np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.mark.parametrize("size", [5, 23, 38])
def test_the_double_double_lu_is_the_scalar_one_bit_for_bit(size):
    """dd_lu_factor's fused products and vectorized row updates, dd_lu_solve's columns side
    by side: the factors, pivots and solutions equal the scalar elimination's with Dekker's
    split product bit for bit, on a near-flat Gaussian system as RBF-GE's (entries
    1 - 0.01 r^2 + ...: what double-double is for) and a random one."""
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
        assert same_bits(ah, bh) and same_bits(al, bl)
        rh, rl = rng.standard_normal((size, 3)), np.zeros((size, 3))
        sh, sl = rh.copy(), rl.copy()
        dd_lu_solve(ah, al, piv, rh, rl)
        scalar_dd_lu_solve(bh, bl, piv_ref, sh, sl)
        assert same_bits(rh, sh) and same_bits(rl, sl)


def reproduction_error_by_digits(centers, points, indptr, indices, N, dN, h, degree):
    """The reproduction check as it spelled each tuple's factors out of its code's digits at
    every neighbour (before issue 28's rebuilds listed them once), in Python floats."""
    dim = centers.shape[1]
    out = np.empty(len(centers))
    for i in range(len(centers)):
        value0, value, grad = 0.0, [], []
        for p in range(indptr[i], indptr[i + 1]):
            s = [(points[indices[p], k] - centers[i, k]) / h for k in range(dim)]
            value0 += N[p] * 1.0
            q = 0
            for d in range(1, degree + 1):
                for code in range(dim**d):
                    term, gterm = N[p], [h * dN[c, p] for c in range(dim)]
                    place = dim ** (d - 1)
                    for _ in range(d):
                        k = (code // place) % dim
                        term *= s[k]
                        gterm = [g * s[k] for g in gterm]
                        place //= dim
                    if q == len(value):
                        value.append(0.0)
                        grad.append([0.0] * dim)
                    value[q] += term
                    grad[q] = [a + b for a, b in zip(grad[q], gterm, strict=True)]
                    q += 1
        worst, q = abs(value0 - 1.0), 0
        for d in range(1, degree + 1):
            for code in range(dim**d):
                worst = max(worst, abs(value[q]))
                for c in range(dim):
                    worst = max(worst, abs(grad[q][c] - (1.0 if d == 1 and code == c else 0.0)))
                q += 1
        out[i] = worst
    return out


@pytest.mark.parametrize("family, degree", [("mls_s4", 2), ("rbf_phs", 3), ("rbf_phs", 4)])
def test_the_reproduction_check_is_the_one_that_spelled_out_its_tuples(family, degree):
    """polynomial_reproduction_error with its tuples' factors listed once gives the values
    of the check that spelled them out of each code's digits, bit for bit."""
    from sphpf.approx import build_interpolants, polynomial_reproduction_error

    rng = np.random.default_rng(degree)
    points = np.stack(np.meshgrid(np.arange(12.0), np.arange(12.0)), -1).reshape(-1, 2)
    points += 0.2 * rng.standard_normal(points.shape)
    centers = points[(np.abs(points - 5.5) < 3).all(axis=1)]
    h = 3.5
    interp = build_interpolants(family, centers, points, h, degree=degree, power=7 if
                                degree == 4 else 3)
    out = np.empty(len(centers))
    polynomial_reproduction_error(centers, points, interp.indptr, interp.indices, interp.N,
                                  interp.dN, h, degree, out)
    expected = reproduction_error_by_digits(centers, points, interp.indptr, interp.indices,
                                            interp.N, interp.dN, h, degree)
    assert same_bits(out, expected)
