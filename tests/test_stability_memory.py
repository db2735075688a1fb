"""Issue 10's memory fixes keep results bit for bit, and the peak per particle stays low.

The spectrum check takes the Gershgorin sums over blocks of rows: they must give exactly
scipy's ``(m - diag m).sum(axis=1)``, on canonical matrices and on the unsorted ones the
folded Laplacian is (scipy orders those rows differently); its growth screen's float32
``m + r I`` shares m's index arrays. A subprocess measures the peak resident memory of a
2e4-particle build, spectrum check and steps.
"""

import json
import os
import subprocess
import sys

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


PEAK_SCRIPT = """
import json, numpy as np
from sphpf.bench import bench_config, peak_rss
from sphpf.discretization.build import discretize
from sphpf.models.kobayashi import KobayashiParams
from sphpf.solvers.sph_pfm import Stepper
from sphpf.stability import forward_euler_report
warm = discretize(bench_config(4500, "mls_s4"))  # compiled code loaded: a fixed cost
forward_euler_report(warm.ops.folded_laplacian())
Stepper(warm.ops, KobayashiParams(), np.zeros(warm.ops.n_domain),
        np.zeros(warm.ops.n_domain), 1e-6).step()
del warm
open("/proc/self/clear_refs", "w").write("5")  # the peak from here on
base = peak_rss()
disc = discretize(bench_config(25000, "mls_s4"))
forward_euler_report(disc.ops.folded_laplacian())
n = disc.ops.n_domain
stepper = Stepper(disc.ops, KobayashiParams(), np.zeros(n), np.zeros(n), 1e-6)
stepper.step()
print(json.dumps({"per_particle": (peak_rss() - base) / n,
                  "pairs_per_particle": disc.ops.indptr[-1] / n}))
"""


def test_peak_memory_per_particle_of_build_spectrum_and_steps():
    """Above the loaded code, the data's peak: 36 bytes a pair resident (int32 index, N,
    dN, Laplacian weight) and the folded matrix with its sum temporary (2 x 12 bytes an
    entry) at ~21 pairs: measured 1.42 KiB a particle; before issue 10 1.74 KiB (int64
    indices, the Stepper's copy of them, the matrix copies of the spectrum check). The
    1.6 KiB bound leaves 11 % for allocator noise and fails with those copies back."""
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "MALLOC_MMAP_THRESHOLD_": "131072"}
    done = subprocess.run([sys.executable, "-c", PEAK_SCRIPT], capture_output=True,
                          text=True, env=env, check=True)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert 20 <= result["pairs_per_particle"] <= 23
    assert result["per_particle"] < 1.6 * 1024, result
