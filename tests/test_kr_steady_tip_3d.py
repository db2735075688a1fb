"""Study ``kr_steady_tip_3d`` (the 3D Karma-Rappel steady tip on the 3D band): the report's
3D Ivantsov Peclet number against the exponential integral's tabulated value, the export
of the band's final phi as VTK image data read back, and a reduced run whose early tip
velocity is the study's."""

import base64
import math
import re

import numpy as np
import pytest
import xarray as xr
from conftest import composed, report_module
from scipy.special import erf

from sphpf.diagnostics import axis_tip_curvature_radius, last_crossing
from sphpf.export import write_vti
from sphpf.io import load
from sphpf.runner import run


def test_the_3d_ivantsov_peclet_number_inverts_delta_of_p():
    """Delta = P e^P E1(P): at P = 1, e E1(1) = 2.718281828 x 0.219383934 = 0.596347
    (E1(1) from Abramowitz & Stegun, Table 5.1), so Delta = 0.596347 gives P = 1."""
    report = report_module("kr_steady_tip_3d")
    assert report.ivantsov_peclet(math.e * 0.219383934) == pytest.approx(1.0, abs=1e-8)
    # and the paraboloid grows more slowly than the 2D parabola at the same Delta
    assert report.ivantsov_peclet(0.45) < 1.0


@pytest.mark.parametrize("radius", [6.0, 14.1])
@pytest.mark.parametrize("tip", [40.0, 40.3, 40.55])
@pytest.mark.parametrize("first", [0.0, 0.4])
def test_the_tip_curvature_radius_of_a_paraboloid_and_a_sphere(radius, tip, first):
    """:func:`sphpf.diagnostics.axis_tip_curvature_radius` on three rows of tanh profiles
    sampled at 0.8 W0 (from the axis, ``first`` = 0, as the band's nodes lie; or from half a
    spacing off it, as the grid's cells), tips at three places between the nodes: every
    level set of ``tanh((x_t - x - r^2 / (2 rho)) / sqrt 2)`` is a paraboloid of radius rho,
    read to round-off (artanh makes the profile linear, and the contour's y^4 term is
    solved for); a sphere of radius R leaves its y^6 term, about y^6 / (16 R^5) (measured
    3.6e-4 of R = 6 from the axis, 1.7e-3 from half a spacing off it, 1e-5 to 3e-5 of
    R = 14.1). A profile that is not a tanh,
    0.999 erf(d / 1.5), still gives R within 2e-3 (measured 1.7e-3 at R = 6)."""
    h = 0.8
    x = np.arange(0.0, 60.0 + 1e-9, h)
    offsets = tuple(first + j * h for j in range(3))
    paraboloid = [np.tanh((tip - x - y**2 / (2 * radius)) / math.sqrt(2)) for y in offsets]
    assert axis_tip_curvature_radius(paraboloid, x, offsets) == pytest.approx(radius,
                                                                               rel=1e-11)
    distance = [radius - np.hypot(x - (tip - radius), y) for y in offsets]
    sphere = [np.tanh(d / math.sqrt(2)) for d in distance]
    assert axis_tip_curvature_radius(sphere, x, offsets) == pytest.approx(
        radius, rel=2e-3 if radius < 10 else 1e-4)
    not_tanh = [0.999 * erf(d / 1.5) for d in distance]
    assert axis_tip_curvature_radius(not_tanh, x, offsets) == pytest.approx(radius, rel=2e-3)
    # three equal rows: a contour that does not bend back from the axis has no tip radius
    assert math.isnan(axis_tip_curvature_radius(sphere[:1] * 3, x, offsets))


def test_the_fine_phi_exports_as_image_data_with_x_fastest(tmp_path):
    field = np.arange(4 * 3 * 2, dtype=np.float32).reshape(4, 3, 2) / 10.0  # [x, y, z]
    coords = {f"fine_{a}": (f"fine_{a}", 0.8 * np.arange(n))
              for a, n in zip("xyz", field.shape, strict=True)}
    ds = xr.Dataset({"phi_fine": (("fine_x", "fine_y", "fine_z"), field)}, coords=coords)
    (path,) = write_vti(ds, tmp_path)
    text = path.read_text()
    assert 'WholeExtent="0 3 0 2 0 1"' in text and 'Spacing="0.8 0.8 0.8"' in text
    payload = base64.b64decode(re.search(r'format="binary">\s*(\S+)\s*<', text).group(1))
    count = int(np.frombuffer(payload[:4], "<u4")[0])
    values = np.frombuffer(payload[4:], "<f4")
    assert count == values.nbytes == field.nbytes
    # VTK's point (i, j, k) is the value at i + nx (j + ny k)
    for i, j, k in ((1, 0, 0), (0, 2, 0), (3, 1, 1)):
        assert values[i + 4 * (j + 3 * k)] == field[i, j, k]


# The reduced case: the study's run (experiments/kr_steady_tip_3d.yaml: band 0.8 W0 over heat
# particles at 3.2 W0 read by tricubic rows, Delta 0.45, eps4 0.0171, a 10 W0 seed) in a 48 W0
# cube octant to t = 40 (the last record at 40.49), V the slope over the last 20 tau0.
# The heat has not reached the wall by then: the 96 W0 octant gives the same V to 1e-9, and
# the study's own V over the same records (its run in the 384 x 160 x 160 octant,
# reports/results/kr_steady_tip_3d) is the reduced run's to 1e-8 (measured). The tolerance,
# 1e-4, fails any change of the method or of its steps: the trilinear ring of the study's
# first run gave 0.18471190 (-8.0e-4), the heat particles at 2.4 W0 instead of 3.2 move V by
# +1.0 %, the all-particle run at 0.8 W0 by +4.9 %.
REDUCED = ["+experiment=kr_steady_tip_3d", "geometry.length=48", "geometry.width=null",
           "t_end=40", "scene.velocity_window=20", "output.plot=false"]
STUDY_V_40 = 0.18485964  # W0 / tau0: the study's slope over its records t = 25.3-40.5


def test_reduced_run_early_velocity_matches_the_study(tmp_path):
    ds = load(run(composed(*REDUCED, base=()), tmp_path))
    assert ds.attrs["status"] == "completed"
    measured = float(ds.tip_velocity.values[-1])
    print(f"V(40) = {measured:.8f} against the study's {STUDY_V_40:.8f} "
          f"({measured / STUDY_V_40 - 1:+.2e})")
    assert measured == pytest.approx(STUDY_V_40, rel=1e-4)
    # the band's final phi (phi_fine, float32) holds the tip the probe read on the key grid,
    # to float32's rounding of phi (1e-7 of it, over a slope of about 0.5 / W0)
    axis = ds.phi_fine.values[:, 0, 0]
    assert last_crossing(ds.fine_x.values, axis, 0.0) == pytest.approx(
        float(ds.tip_phi0.values[-1]), abs=1e-5)
    # the recorded tip curvature (the key grid's plane z = 0) is the report's on phi_fine,
    # in the plane z = 0 and in y = z (a fourfold axis: both principal curvatures equal)
    report = report_module("kr_steady_tip_3d")
    recorded = float(ds.tip_radius_curvature.values[-1])
    assert report.tip_curvature_radius(ds) == pytest.approx(recorded, rel=1e-4)
    assert report.tip_curvature_radius(ds, diagonal=True) == pytest.approx(recorded, rel=1e-3)
