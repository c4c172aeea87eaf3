"""Recognition, templates and the gallery from Python: against the CLI, known circles and round trips."""
import json
import sqlite3
import threading
import time

import numpy as np
import pytest

import wfiris


@pytest.fixture(scope="module")
def recognizer():
    return wfiris.Recognizer()


def drawn_eye(cx=161.3, cy=138.6, r_pupil=31.0, r_iris=86.0, seed=1):
    """A 320 × 280 eye of known circles: a dark pupil, a textured iris, a bright sclera (float64 in [0, 1])."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:280, 0:320]
    r = np.hypot(x - cx, y - cy)
    theta = np.arctan2(y - cy, x - cx)
    texture = 0.08 * np.sin(23 * theta + 0.15 * r) + 0.05 * np.cos(37 * theta - 0.3 * r)
    img = np.where(r < r_pupil, 0.08, np.where(r < r_iris, 0.42 + texture, 0.75))
    return np.clip(img + rng.normal(0, 0.01, img.shape), 0, 1)


def test_known_circles_are_found(recognizer):
    enc = recognizer.encode(drawn_eye())
    seg = enc.segmentation
    assert abs(seg["pupil"]["x"] - 161.3) < 2 and abs(seg["pupil"]["y"] - 138.6) < 2
    assert abs(seg["pupil"]["r"] - 31.0) < 0.05 * 31.0
    assert abs(seg["limbus"]["r"] - 86.0) < 0.05 * 86.0
    values, valid = enc.texture
    assert values.dtype == np.float32 and valid.dtype == np.bool_ and values.shape == valid.shape
    assert valid.mean() > 0.5


def test_an_image_as_uint8_float32_or_float64_gives_the_same_template(recognizer, casia):
    path = casia / "001" / "001_1_1.jpg"
    img = wfiris.read_image(path)
    assert img.dtype == np.float32 and img.shape == (280, 320)
    as_u8 = np.round(img * 255).astype(np.uint8)
    a = recognizer.encode(as_u8).template
    assert recognizer.encode(img).template == a
    assert recognizer.encode(img.astype(np.float64)).template == a
    assert recognizer.encode_file(path).template == a
    # A non-contiguous view is read in its logical order.
    flipped = np.ascontiguousarray(as_u8[:, ::-1])[:, ::-1]
    assert recognizer.encode(flipped).template == a


def test_segmentation_equals_the_cli(recognizer, casia, cli):
    path = casia / "003" / "003_2_1.jpg"
    [row] = json.loads(cli("segment", path))
    seg = recognizer.encode_file(path).segmentation
    for circle in ("pupil", "limbus"):
        for k in ("x", "y", "r"):
            assert seg[circle][k] == pytest.approx(row[circle][k], abs=1e-4)


def test_same_eye_matches_and_another_does_not(recognizer, casia):
    a = recognizer.encode_file(casia / "001" / "001_1_1.jpg").template
    b = recognizer.encode_file(casia / "001" / "001_2_1.jpg").template
    c = recognizer.encode_file(casia / "002" / "002_1_1.jpg").template
    same, other = recognizer.compare(b, a), recognizer.compare(c, a)
    assert same["accepted"] and same["score"] > recognizer.threshold
    assert not other["accepted"] and other["score"] < recognizer.threshold
    # s = 1 − 2·HD.
    assert same["score"] == pytest.approx(1 - 2 * same["hamming_distance"], abs=1e-12)
    assert recognizer.compare(a, a)["score"] == pytest.approx(1.0)


def test_a_template_round_trips_and_damage_is_refused(recognizer):
    t = recognizer.encode(drawn_eye()).template
    data = t.to_bytes()
    back = wfiris.Template.from_bytes(data)
    assert back == t and back.encoder == t.encoder and back.shape == t.shape
    code, mask = t.bits()
    assert code.shape == t.shape and int(mask.sum()) == t.valid_bits
    for bad in (data[:-1], data[: len(data) // 2], b"", data[:8] + bytes([data[8] ^ 0xFF]) + data[9:]):
        with pytest.raises(ValueError):
            wfiris.Template.from_bytes(bad)


@pytest.mark.parametrize("image, words", [
    (np.zeros((10, 10, 3)), "3-D"),
    (np.zeros((100, 100), dtype=np.int32), "int32"),
    (np.full((100, 100), np.nan), "NaN"),
    (np.full((100, 100), 2.0), "[0, 1]"),
    (np.full((100, 100), 255.0), "median"),
    ([[0.1, 0.2], [0.3, 0.4]], "list"),
    (np.zeros((0, 5), dtype=np.uint8), "image"),
    (np.full((280, 320), 0.5), "eye"),
])
def test_bad_images_raise_value_error(recognizer, image, words):
    with pytest.raises(ValueError, match=None) as e:
        recognizer.encode(image)
    assert words in str(e.value) and "\n" not in str(e.value)


def test_a_missing_or_corrupt_file_raises(recognizer, tmp_path):
    with pytest.raises(OSError):
        wfiris.read_image(tmp_path / "missing.jpg")
    bad = tmp_path / "bad.jpg"
    bad.write_bytes(b"\xff\xd8\xff\xe0 not really a jpeg")
    with pytest.raises(ValueError):
        recognizer.encode_file(bad)


def test_enrol_verify_identify_through_the_gallery(recognizer, casia, tmp_path):
    db = tmp_path / "gallery.db"
    g = wfiris.Gallery(db)
    enrolled = {}
    for eye in ("001", "002", "003"):
        templates = [recognizer.encode_file(casia / eye / f"{eye}_1_{i}.jpg").template for i in (1, 2, 3)]
        rows = g.enroll(eye, "left", templates, names=[f"{eye}_1_{i}.jpg" for i in (1, 2, 3)])
        assert len(rows) == 3
        enrolled[eye] = templates
    # The stored templates come back byte for byte, in order, each a separate template.
    stored = g.templates("002")
    assert [s["template"] for s in stored] == enrolled["002"]
    assert [s["source"] for s in stored] == ["002_1_1.jpg", "002_1_2.jpg", "002_1_3.jpg"]
    assert {(e["subject"], e["templates"]) for e in g.list()} == {("001", 3), ("002", 3), ("003", 3)}
    probe = recognizer.encode_file(casia / "002" / "002_2_1.jpg").template
    v = g.verify("002", probe, recognizer)
    assert v["accepted"] and v["templates_compared"] == 3
    assert not g.verify("001", probe, recognizer)["accepted"]
    ranked = g.identify(probe, recognizer, top=3)
    assert ranked[0]["id"] == "002" and ranked[0]["accepted"]
    # Enrolling an eye twice is refused unless appended; nothing is lost.
    with pytest.raises(ValueError):
        g.enroll("002", "left", enrolled["001"])
    assert len(g.templates("002")) == 3
    assert g.remove("003") == 3
    del g
    # Reopened read-only, everything is there and nothing can be written.
    ro = wfiris.Gallery(db, read_only=True)
    assert len(ro.templates()) == 6
    with pytest.raises(ValueError):
        ro.enroll("004", "left", enrolled["001"])


def test_a_damaged_or_foreign_gallery_raises_os_error(tmp_path):
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(OSError):
        wfiris.Gallery(junk)
    foreign = tmp_path / "foreign.db"
    con = sqlite3.connect(foreign)
    con.execute("create table t (x)")
    con.commit()
    con.close()
    with pytest.raises(OSError):
        wfiris.Gallery(foreign)
    assert foreign.read_bytes()[:16] == b"SQLite format 3\x00"


def longest_pause_s(call):
    """Runs `call` while another Python thread ticks; returns (the call's duration, the longest gap between ticks)."""
    stamps, done = [], threading.Event()

    def tick():
        while not done.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    time.sleep(0.01)
    start = time.perf_counter()
    try:
        call()
    finally:
        end = time.perf_counter()
        done.set()
        t.join()
    inside = [s for s in stamps if start <= s <= end]
    gaps = np.diff([start, *inside, end])
    return end - start, float(gaps.max())


def test_long_calls_release_the_gil():
    # One call of about a second (60 PSFs): had it held the GIL, the other thread would have stopped for all of it.
    cam = wfiris.Camera.preset("wfc-cubic")
    duration, pause = longest_pause_s(lambda: cam.mtf(list(np.linspace(18, 28, 60)), [10.0, 20.0]))
    assert duration > 0.2 and pause < 0.25 * duration, (duration, pause)
