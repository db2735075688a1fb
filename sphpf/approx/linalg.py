"""Small dense solves inside Numba kernels: LU with partial pivoting and a 1-norm
condition estimate (Hager's method), used per center by the RBF and MLS builders.

Everything works in caller-provided scratch arrays so the builders allocate nothing per
center. The matrices (``a``, ``lu``, ``b``) are passed as 2-D views (``x[:n, :]``,
``x[:, :]``: Numba's layout ``A``) by every caller, so that each function compiles once: a
C-contiguous array in one caller and a view in another would compile it twice on a fresh
clone's first run. The double-double factorization's matrices are C-contiguous instead (each
caller's flat scratch reshaped to the system's size): its row updates then vectorize
(:func:`_dd_row_update`).
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic


@njit(cache=True)
def lu_factor(a, piv):
    """In-place LU factorization with partial pivoting of the square ``a``.

    Returns False when a pivot is exactly zero (singular matrix).
    """
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            lik = a[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= lik * a[k, j]
    return True


@njit(cache=True)
def lu_solve(lu, piv, b):
    """Solve ``A x = b`` in place for the columns of ``b`` (n, k) from ``lu_factor``."""
    n = lu.shape[0]
    ncol = b.shape[1]
    for k in range(n):
        p = piv[k]
        if p != k:
            for c in range(ncol):
                b[k, c], b[p, c] = b[p, c], b[k, c]
    for c in range(ncol):
        for i in range(1, n):
            s = b[i, c]
            for j in range(i):
                s -= lu[i, j] * b[j, c]
            b[i, c] = s
        for i in range(n - 1, -1, -1):
            s = b[i, c]
            for j in range(i + 1, n):
                s -= lu[i, j] * b[j, c]
            b[i, c] = s / lu[i, i]


@njit(cache=True)
def lu_solve_transposed(lu, piv, b):
    """Solve ``A^T x = b`` in place for a single column ``b`` (n,) from ``lu_factor``."""
    n = lu.shape[0]
    # A = P^T L U with the row swaps of piv, so A^T x = b is U^T L^T P x = b.
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= lu[j, i] * b[j]
        b[i] = s / lu[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= lu[j, i] * b[j]
        b[i] = s
    for k in range(n - 1, -1, -1):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]


@njit(cache=True)
def norm1(a):
    """Matrix 1-norm (largest absolute column sum)."""
    n, m = a.shape
    best = 0.0
    for j in range(m):
        s = 0.0
        for i in range(n):
            s += abs(a[i, j])
        if s > best:
            best = s
    return best


@njit(cache=True)
def inverse_norm1_estimate(lu, piv, work):
    """Hager's estimate of ``||A^-1||_1`` from an LU factorization (a lower bound that is
    almost always within a small factor of the truth). ``work`` is (n, 2) scratch."""
    n = lu.shape[0]
    x = work[:, 0:1]
    for i in range(n):
        x[i, 0] = 1.0 / n
    estimate = 0.0
    for _ in range(5):
        lu_solve(lu, piv, x)  # y = A^-1 x
        new_estimate = 0.0
        for i in range(n):
            new_estimate += abs(x[i, 0])
        z = work[:, 1]
        for i in range(n):
            z[i] = 1.0 if x[i, 0] >= 0.0 else -1.0
        lu_solve_transposed(lu, piv, z)  # z = A^-T sign(y)
        jmax = 0
        zmax = abs(z[0])
        for i in range(1, n):
            if abs(z[i]) > zmax:
                zmax = abs(z[i])
                jmax = i
        if new_estimate <= estimate:
            break
        estimate = new_estimate
        for i in range(n):
            x[i, 0] = 0.0
        x[jmax, 0] = 1.0
    return estimate


@njit(cache=True)
def binomial(n, k):
    """n choose k for small non-negative integers (exact in int64)."""
    if k < 0 or k > n:
        return 0
    out = 1
    for t in range(1, k + 1):
        out = out * (n - k + t) // t
    return out


@njit(cache=True)
def poly_size(dim, degree):
    """Number of monomials of total degree <= ``degree`` in ``dim`` variables."""
    return binomial(dim + degree, dim)


@njit(cache=True)
def poly_basis(s, degree, p):
    """Monomials of total degree <= ``degree`` of the local coordinate ``s`` into ``p``.

    Graded, and within a degree in lexicographic order of the factors' indices
    ``k_1 <= k_2 <= ... <= k_d``: [1, s_k, s_k s_l (k <= l), s_k s_l s_m (k <= l <= m), ...].
    Degree d + 1 is built from degree d: the monomials of degree d whose first index is
    >= k form the block's last C(dim - k + d - 1, d) entries (lexicographic order), and
    s_k times each of them, k = 0..dim-1, gives degree d + 1 in order. So ``s_k s_l`` is
    the product of the two coordinates, as it always was, and degree 3 and 4 cost one
    product per monomial.
    """
    dim = s.shape[0]
    p[0] = 1.0
    if degree >= 1:
        for k in range(dim):
            p[1 + k] = s[k]
    end = 1 + dim  # one past the block of degree d in p
    for d in range(1, degree):
        q = end
        for k in range(dim):
            for t in range(end - binomial(dim - k + d - 1, d), end):
                p[q] = s[k] * p[t]
                q += 1
        end = q


@njit(cache=True)
def poly_basis_gradient_at_origin(dim, degree, dp):
    """d p_q / d s_k at s = 0 into ``dp`` (dim, m): only the linear monomials survive
    (every monomial of degree >= 2 has a zero gradient at the origin)."""
    dp[:, :] = 0.0
    if degree >= 1:
        for k in range(dim):
            dp[k, 1 + k] = 1.0


# --- double-double arithmetic (a value is hi + lo with |lo| <= ulp(hi)/2) -----------------
# Used for local systems whose condition number exceeds what double precision resolves
# (near-flat RBF-GE, DESIGN note 7): the matrix entries stay doubles, the elimination is
# carried in ~106-bit arithmetic. Error-free transformations after Dekker and Knuth. A
# product's error is one fused multiply-add (``_fma``): exact, as Dekker's split product
# is (for products and errors in the normal range: entries of order one here), so the same
# bits, at 2 operations against 17 (1.5-1.7x the double-double elimination's speed); where
# the CPU has no FMA, LLVM calls libm's fma, exact too.


@intrinsic
def _fma(typingctx, a, b, c):
    """``a * b + c`` rounded once (LLVM's ``llvm.fma.f64``)."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, sig, args):
        double = ir.DoubleType()
        fma = builder.module.declare_intrinsic("llvm.fma", [double],
                                               ir.FunctionType(double, [double] * 3))
        return builder.call(fma, args)

    return signature, codegen


@njit(cache=True, inline="always")
def _two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@njit(cache=True, inline="always")
def _quick_two_sum(a, b):
    s = a + b
    return s, b - (s - a)


@njit(cache=True, inline="always")
def _two_prod(a, b):
    p = a * b
    return p, _fma(a, b, -p)


@njit(cache=True, inline="always")
def dd_add(ah, al, bh, bl):
    s, e = _two_sum(ah, bh)
    t, f = _two_sum(al, bl)
    e += t
    s, e = _quick_two_sum(s, e)
    e += f
    return _quick_two_sum(s, e)


@njit(cache=True, inline="always")
def dd_mul(ah, al, bh, bl):
    p, e = _two_prod(ah, bh)
    e += ah * bl + al * bh
    return _quick_two_sum(p, e)


@njit(cache=True, inline="always")
def dd_div(ah, al, bh, bl):
    q1 = ah / bh
    ph, pl = dd_mul(q1, 0.0, bh, bl)
    rh, rl = dd_add(ah, al, -ph, -pl)
    q2 = rh / bh
    ph, pl = dd_mul(q2, 0.0, bh, bl)
    rh, rl = dd_add(rh, rl, -ph, -pl)
    q3 = rh / bh
    q1, q2 = _quick_two_sum(q1, q2)
    return dd_add(q1, q2, q3, 0.0)


@njit(cache=True)
def _dd_row_update(yh, yl, xh, xl, ah, al):
    """``y -= a x`` element by element in double-double over contiguous rows: a loop LLVM
    vectorizes (1.7-2x the factorization's speed at 23-38 unknowns, before ``_fma``), each element's
    operations those of the scalar loop, so the result is the same bit for bit."""
    for j in range(yh.shape[0]):
        ph, pl = dd_mul(ah, al, xh[j], xl[j])
        yh[j], yl[j] = dd_add(yh[j], yl[j], -ph, -pl)


@njit(cache=True)
def dd_lu_factor(ah, al, piv):
    """In-place double-double LU with partial pivoting of ``ah + al``; False if singular.
    ``ah`` and ``al`` are C-contiguous (the callers' scratch reshaped to the system's size):
    their rows' updates are contiguous slices (:func:`_dd_row_update`)."""
    n = ah.shape[0]
    for k in range(n):
        p = k
        big = abs(ah[k, k])
        for i in range(k + 1, n):
            if abs(ah[i, k]) > big:
                big = abs(ah[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                ah[k, j], ah[p, j] = ah[p, j], ah[k, j]
                al[k, j], al[p, j] = al[p, j], al[k, j]
        for i in range(k + 1, n):
            lh, ll = dd_div(ah[i, k], al[i, k], ah[k, k], al[k, k])
            ah[i, k] = lh
            al[i, k] = ll
            if lh != 0.0:
                _dd_row_update(ah[i, k + 1:], al[i, k + 1:], ah[k, k + 1:], al[k, k + 1:],
                               lh, ll)
    return True


@njit(cache=True)
def dd_lu_solve(ah, al, piv, bh, bl):
    """Solve in place for the columns of ``bh + bl`` (n, k) from ``dd_lu_factor``. The
    columns' sums run side by side (the column innermost, each row's entry its own
    accumulator): three independent chains of dependent double-double operations where one
    column after the other was one; each column's operations and their order are the same,
    so the solution is too, bit for bit."""
    n = ah.shape[0]
    ncol = bh.shape[1]
    for k in range(n):
        p = piv[k]
        if p != k:
            for c in range(ncol):
                bh[k, c], bh[p, c] = bh[p, c], bh[k, c]
                bl[k, c], bl[p, c] = bl[p, c], bl[k, c]
    for i in range(1, n):
        for j in range(i):
            for c in range(ncol):
                ph, pl = dd_mul(ah[i, j], al[i, j], bh[j, c], bl[j, c])
                bh[i, c], bl[i, c] = dd_add(bh[i, c], bl[i, c], -ph, -pl)
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            for c in range(ncol):
                ph, pl = dd_mul(ah[i, j], al[i, j], bh[j, c], bl[j, c])
                bh[i, c], bl[i, c] = dd_add(bh[i, c], bl[i, c], -ph, -pl)
        for c in range(ncol):
            bh[i, c], bl[i, c] = dd_div(bh[i, c], bl[i, c], ah[i, i], al[i, i])
