"""Issue 10's memory fixes keep results bit for bit, and the arrays that set the peak are shared.

The spectrum check takes the Gershgorin sums over blocks of rows: they must give exactly
scipy's ``(m - diag m).sum(axis=1)``, on canonical matrices and on the unsorted ones the
folded Laplacian is (scipy orders those rows differently); its growth screen's float32
``m + r I`` shares m's index arrays; the stepper shares the operators' pair arrays. The
peak memory per particle is measured by ``python -m sphpf.bench``, not here.
"""


import numpy as np
import scipy.sparse as sp

from sphpf.stability import _screen_matrix, gershgorin_dt


def _matrices():
    rng = np.random.default_rng(3)
    n, k = 9000, 9  # above the 8192-row Gershgorin block
    columns = np.sort(rng.choice(n, (n, k)), axis=1)
    columns[:, 0] = np.arange(n)  # every row stores its diagonal
    dense_rows = [np.unique(row) for row in columns]
    indptr = np.r_[0, np.cumsum([len(r) for r in dense_rows])]
    indices = np.concatenate(dense_rows)
    data = rng.standard_normal(len(indices))
    canonical = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    # an unsorted dup-free matrix as a product leaves it, like the folded Laplacian
    unsorted = (canonical + sp.csr_matrix(canonical[:, :50] @ sp.random(50, n, 0.01, rng=rng)))
    assert canonical.has_canonical_format and not unsorted.has_canonical_format
    return canonical, unsorted


def test_screen_matrix_is_the_shifted_matrix_in_float32_on_shared_indices():
    for m in _matrices():
        expected = (m + 7.25 * sp.identity(m.shape[0], format="csr")).astype(np.float32)
        screen = _screen_matrix(m, 7.25)
        assert screen.dtype == np.float32 and np.shares_memory(screen.indices, m.indices)
        x = np.random.default_rng(0).standard_normal(m.shape[0]).astype(np.float32)
        np.testing.assert_allclose(screen @ x, expected @ x, rtol=1e-5, atol=1e-5)
    missing = sp.csr_matrix(np.array([[0.0, 1.0], [2.0, 3.0]]))  # row 0 stores no diagonal
    np.testing.assert_array_equal(_screen_matrix(missing, 0.5).toarray(),
                                  [[0.5, 1.0], [2.0, 3.5]])


def test_blocked_gershgorin_is_scipys():
    for m in _matrices():
        off = m - sp.diags(m.diagonal())
        worst = np.max(np.asarray(off.sum(axis=1)).ravel() +
                       np.asarray(abs(off).sum(axis=1)).ravel())
        assert gershgorin_dt(m) == 2.0 / worst


def test_the_step_and_the_spectrum_check_share_the_pair_indices():
    """Issue 10's memory fixes, checked as the mechanism rather than as a peak-memory
    figure (the figure, ~1.4 KiB a particle, is ``python -m sphpf.bench``'s
    ``peak_above_start_per_particle``): the pair indices are int32, the stepper streams the
    operators' own index and weight arrays (no copy), and the spectrum check's screen
    matrix shares the folded Laplacian's indices."""
    from sphpf.bench import bench_config
    from sphpf.discretization.build import discretize
    from sphpf.models.kobayashi import KobayashiParams
    from sphpf.solvers.sph_pfm import Stepper

    disc = discretize(bench_config(900, "mls_s4"))
    ops, n = disc.ops, disc.ops.n_domain
    assert ops.indices.dtype == np.int32
    assert 20 <= ops.indptr[-1] / n <= 23  # the pairs per particle the fixes were sized at
    stepper = Stepper(ops, KobayashiParams(), np.zeros(n), np.zeros(n), 1e-6)
    for mine, theirs in ((stepper._indices, ops.indices), (stepper._lap, ops.laplacian),
                         (stepper._dNdx, ops.dNdx), (stepper._dNdy, ops.dNdy)):
        assert np.shares_memory(mine, theirs)
    folded = ops.folded_laplacian()
    assert np.shares_memory(_screen_matrix(folded, 1.0).indices, folded.indices)
