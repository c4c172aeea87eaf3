"""Cameras from Python against the CLI and against analytic optics."""
import json
import math

import numpy as np
import pytest

import wfiris


@pytest.mark.parametrize("name", wfiris.Camera.presets())
def test_mtf_equals_the_cli_rows(cli, name):
    distances, freqs = [18, 20, 21.5, 25, 28], [0, 5, 10, 20, 40, 60]
    cam = wfiris.Camera.preset(name)
    mtf = cam.mtf(distances_in=distances, freqs_lpmm=freqs)
    assert mtf.shape == (5, 6) and mtf.dtype == np.float64
    out = json.loads(cli("optics", "mtf", "--optics", name, "--distances-in", "18,20,21.5,25,28",
                         "--freqs-lpmm", "0,5,10,20,40,60", "--format", "json"))
    expected = np.array([row["mtf"] for row in out["rows"]])
    np.testing.assert_allclose(mtf, expected, rtol=0, atol=1e-12)
    # The pixel aperture's MTF too.
    out = json.loads(cli("optics", "mtf", "--optics", name, "--distances-in", "21.5", "--freqs-lpmm", "10,40",
                         "--pixel", "--format", "json"))
    np.testing.assert_allclose(cam.mtf([21.5], [10, 40], pixel=True)[0], out["rows"][0]["mtf"], rtol=0, atol=1e-12)


def diffraction_limited_mtf(nu):
    """The aberration-free MTF of a circular pupil at nu = f / cutoff (Goodman, Introduction to Fourier Optics)."""
    return 2 / math.pi * (math.acos(nu) - nu * math.sqrt(1 - nu * nu))


def test_mtf_is_one_at_zero_and_below_the_diffraction_limit():
    cam = wfiris.Camera.preset("traditional")
    freqs = [0.0, 20.0, 50.0, 100.0]
    mtf = cam.mtf([21.5, 24.0], freqs)
    np.testing.assert_allclose(mtf[:, 0], 1.0, atol=1e-9)
    for f, column in zip(freqs[1:], mtf[:, 1:].T):
        limit = diffraction_limited_mtf(f / cam.cutoff_lpmm)
        assert np.all(column <= limit + 1e-3), (f, column, limit)
    # 2.5 in beyond focus the plain lens has lost most of its contrast at 50 lp/mm.
    assert mtf[1, 2] < 0.5 * mtf[0, 2]


def test_otf_magnitude_is_the_mtf_and_the_psf_is_normalised():
    cam = wfiris.Camera.preset("wfc-cubic")
    freqs = [5.0, 15.0, 30.0]
    otf = cam.otf([19.0, 23.0], freqs)
    assert otf.dtype == np.complex128
    np.testing.assert_allclose(np.abs(otf), cam.mtf([19.0, 23.0], freqs), rtol=0, atol=1e-12)
    psf, x_um = cam.psf(21.5)
    n = psf.shape[0]
    assert psf.shape == (n, n) and x_um.shape == (n,)
    assert x_um[n // 2] == pytest.approx(0.0, abs=1e-9)
    # The window holds 99.5 % of the energy of a PSF normalised to 1.
    assert 0.99 < float(psf.sum()) <= 1.0 + 1e-6
    # The sample pitch is the PSF engine's, the same on both axes' coordinates.
    assert np.allclose(np.diff(x_um), x_um[1] - x_um[0])


def test_defocus_follows_the_thin_lens():
    cam = wfiris.Camera.preset("traditional")
    w = cam.w020_waves([cam.focus_distance_in, 18.0, 28.0])
    assert abs(w[0]) < 1e-9
    # Nearer than focus and farther have defocus of opposite signs.
    assert w[1] * w[2] < 0


def test_a_camera_survives_toml_and_dict_round_trips_and_edits():
    cam = wfiris.Camera.preset("wfc-cubic")
    assert wfiris.Camera.from_toml(cam.to_toml()).to_toml() == cam.to_toml()
    spec = cam.spec()
    assert wfiris.Camera.from_spec(spec).to_toml() == cam.to_toml()
    # Pixels twice as large halve the Nyquist frequency, 1 / (2 · pitch).
    # (Lengths in a camera file carry their unit, as "4.65 um".)
    assert spec["sensor"]["pitch"] == "4.65 um"
    spec["sensor"]["pitch"] = "9.3 um"
    edited = wfiris.Camera.from_spec(spec)
    assert edited.nyquist_lpmm == pytest.approx(cam.nyquist_lpmm / 2, rel=1e-12)
    assert edited.nyquist_lpmm == pytest.approx(1000 / (2 * 9.3), rel=1e-12)


def test_a_camera_file_loads(tmp_path):
    path = tmp_path / "cam.toml"
    path.write_text(wfiris.Camera.preset("commercial-f8").to_toml())
    assert wfiris.Camera.from_file(path).to_toml() == wfiris.Camera.preset("commercial-f8").to_toml()


@pytest.mark.parametrize("call, error", [
    (lambda c: c.mtf([-1.0], [10.0]), ValueError),
    (lambda c: c.mtf([float("nan")], [10.0]), ValueError),
    (lambda c: c.mtf([20.0], [-5.0]), ValueError),
    (lambda c: c.mtf([], [10.0]), ValueError),
    (lambda c: c.psf(20.0, window_um=-3.0), ValueError),
    (lambda c: wfiris.Camera.preset("no-such-camera"), ValueError),
    (lambda c: wfiris.Camera.from_toml("[lens]\nefl_mm = nan\n"), ValueError),
    (lambda c: wfiris.Camera.from_file("/no/such/camera.toml"), OSError),
])
def test_bad_input_raises_with_one_line(call, error):
    with pytest.raises(error) as e:
        call(wfiris.Camera.preset("traditional"))
    assert "\n" not in str(e.value) and str(e.value)


def test_a_camera_spec_with_nan_is_refused():
    spec = wfiris.Camera.preset("traditional").spec()
    spec["lens"]["efl_mm"] = float("nan")
    with pytest.raises(ValueError):
        wfiris.Camera.from_spec(spec)
