"""Simulated capture and decoding from Python: against `wfiris capture` / `wfiris decode`, the imaging geometry, and
the error paths."""
import json

import numpy as np
import pytest

import wfiris

EYE = ("001", "001_1_1.jpg")


@pytest.fixture(scope="module")
def cubic():
    return wfiris.Camera.preset("wfc-cubic")


def test_frames_of_an_eye_image_equal_the_cli_capture(casia, cli, tmp_path, cubic):
    eye = casia / EYE[0] / EYE[1]
    out = tmp_path / "frames"
    cli("capture", eye, "--optics", "wfc-cubic", "--distances-in", "20,23", "--trials", "2", "--seed", "7",
        "--out", out)
    frames = cubic.capture(eye, [20, 23], trials=2, seed=7)
    assert [f.shape[0] for f in frames] == [2, 2] and frames[0].dtype == np.float32
    for i, d in enumerate((20, 23)):
        for t in range(2):
            written = wfiris.read_image(out / "wfc-cubic" / "001_1_1" / f"{d}in_{t}.png")
            # The 16-bit PNG holds the 12-bit ADC's DNs exactly, so the frames are the same samples.
            np.testing.assert_array_equal(frames[i][t], written)
    # The eye as a numpy image is the same eye as its file.
    again = cubic.capture(wfiris.read_image(eye), [20, 23], trials=2, seed=7)
    assert all(np.array_equal(a, b) for a, b in zip(frames, again))
    # The enrolment frame (traditional at best focus) is the CLI's too.
    enrolment = wfiris.enrolment_capture(eye, seed=7)
    np.testing.assert_array_equal(enrolment, wfiris.read_image(out / "enrolment.png"))


def test_frames_of_the_synthetic_eye_equal_the_cli_capture(cli, tmp_path):
    out = tmp_path / "f.png"
    cli("capture", "--optics", "traditional", "--distances-in", "21.5", "--eye", "enrolled", "--seed", "11",
        "--out", out)
    [frames] = wfiris.Camera.preset("traditional").capture(None, [21.5], seed=11)
    np.testing.assert_array_equal(frames[0], wfiris.read_image(out))


def test_frames_scale_with_the_magnification_and_blur_with_the_psf():
    cam = wfiris.Camera.preset("traditional")
    near, focus, far = cam.capture(None, [18, 21.5, 26], seed=3)
    # m = v / d with the sensor fixed at the focus conjugate v: the frame's size goes as 1/d.
    for frames, d in ((near, 18), (far, 26)):
        assert frames.shape[2] * d == pytest.approx(focus.shape[2] * 21.5, abs=21.5)
        assert frames.shape[1] * d == pytest.approx(focus.shape[1] * 21.5, abs=21.5)

    def detail(img):
        """Mean squared difference of neighbours (the high-frequency energy)."""
        return float(np.mean(np.diff(img, axis=1) ** 2) + np.mean(np.diff(img, axis=0) ** 2))

    # At the same distance (the same magnification), the cubic mask's raw frame is far less sharp than the plain
    # lens' in focus: its PSF spreads over tens of pixels. Averaged over 8 captures, so that the detail is the eye's
    # rather than the shot noise's.
    # The corneal reflection is left out (a camera file can), so that its clipped light adds no detail of its own.
    def without_reflection(name):
        spec = wfiris.Camera.preset(name).spec()
        spec["illumination"]["cornea_reflectance"] = 0.0
        return wfiris.Camera.from_spec(spec)

    [plain8] = without_reflection("traditional").capture(None, [21.5], trials=8, seed=3)
    [cubic8] = without_reflection("wfc-cubic").capture(None, [21.5], trials=8, seed=3)
    assert detail(cubic8.mean(axis=0)) < 0.5 * detail(plain8.mean(axis=0))
    # Every trial has its own noise.
    two = cam.capture(None, [21.5], trials=2, seed=3)[0]
    assert not np.array_equal(two[0], two[1])
    np.testing.assert_array_equal(two[0], focus[0])


def test_decoding_equals_the_cli_decode(casia, cli, tmp_path, cubic):
    eye = casia / EYE[0] / EYE[1]
    [frames] = cubic.capture(eye, [20], seed=7)
    raw = tmp_path / "raw.png"
    cli("capture", eye, "--optics", "wfc-cubic", "--distances-in", "20", "--seed", "7", "--out", raw)
    for mode, extra in (("bank3", []), ("oracle", ["--distance-in", "20"]), ("single", [])):
        decoded_png = tmp_path / f"{mode}.png"
        said = json.loads(cli("decode", raw, "--optics", "wfc-cubic", "--decode", mode, *extra,
                              "--out", decoded_png))
        decoder = wfiris.Decoder(cubic, mode, distance_in=20 if extra else None)
        for got in (decoder.decode(frames[0]), decoder.decode_file(raw)):
            assert got["filter"] == said["filter"]
            assert got["distance_estimate_in"] == said["distance_estimate_in"]
            # The CLI's decoded frame is a 16-bit PNG, clipped to [0, 1]: equal to within half its step.
            np.testing.assert_allclose(np.clip(got["image"], 0, 1), wfiris.read_image(decoded_png),
                                       atol=0.5 / 65535 + 1e-7)
    assert repr(wfiris.Decoder(cubic)) == "Decoder('wfc-cubic', mode='bank3', filters=3)"
    # A plain lens is never decoded.
    assert wfiris.Decoder(wfiris.Camera.preset("traditional")).mode == "none"


def test_a_decoded_capture_is_recognised_as_its_eye(casia, cubic):
    recognizer = wfiris.Recognizer()
    source = wfiris.read_image(casia / EYE[0] / EYE[1])
    other = wfiris.read_image(casia / "002" / "002_1_1.jpg")
    [frames] = cubic.capture(source, [20], seed=7)
    decoded = wfiris.Decoder(cubic).decode(frames[0])["image"]
    probe = recognizer.encode(decoded).template
    assert recognizer.compare(probe, recognizer.encode(source).template)["accepted"]
    assert not recognizer.compare(probe, recognizer.encode(other).template)["accepted"]


@pytest.mark.parametrize(
    "eye, distances, kwargs, message",
    [
        (np.full((280, 320), np.nan), [21.5], {}, "finite"),
        (np.zeros((4, 280, 320)), [21.5], {}, "2-D"),
        (np.full((280, 320), 0.5), [21.5], {}, ""),  # no eye in it
        (None, [float("nan")], {}, "finite"),
        (None, [], {}, "at least one"),
        (None, [20, 20], {}, "twice"),
        (None, [21.5], {"trials": 0}, "trials"),
        (None, [21.5], {"iris_diameter_mm": -1.0}, "iris_diameter_mm"),
        (None, [21.5], {"sources": 0}, "sources"),
        ("/no/such/eye.png", [21.5], {}, None),
    ],
)
def test_bad_capture_requests_raise(cubic, eye, distances, kwargs, message):
    expected = OSError if message is None else ValueError
    with pytest.raises(expected) as e:
        cubic.capture(eye, distances, **kwargs)
    assert message is None or message in str(e.value)
    assert "\n" not in str(e.value)


def test_bad_decoders_and_frames_raise(cubic, tmp_path):
    with pytest.raises(ValueError, match="unknown mode"):
        wfiris.Decoder(cubic, "sharpen")
    with pytest.raises(ValueError, match="oracle needs the distance"):
        wfiris.Decoder(cubic, "oracle")
    with pytest.raises(ValueError, match="adc_bits"):
        wfiris.Decoder(cubic, adc_bits=17)
    with pytest.raises(ValueError, match="iris_diameter_mm"):
        wfiris.Decoder(cubic, iris_diameter_mm=float("nan"))
    decoder = wfiris.Decoder(cubic, "single")
    with pytest.raises(ValueError, match="larger than the 1024×768 px sensor"):
        decoder.decode(np.zeros((800, 1100), np.float32))
    with pytest.raises(ValueError, match="finite"):
        decoder.decode(np.full((100, 100), np.inf))
    with pytest.raises(OSError):
        decoder.decode_file(tmp_path / "missing.png")
    corrupt = tmp_path / "corrupt.png"
    corrupt.write_bytes(b"\x89PNG\r\n\x1a\n not a png")
    with pytest.raises(ValueError, match="corrupt.png"):
        decoder.decode_file(corrupt)
