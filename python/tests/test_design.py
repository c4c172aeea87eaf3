"""Phase-mask design from Python: against `wfiris design`, and its error paths."""
import json
import pathlib

import numpy as np
import pytest

import wfiris


def small_design():
    """The shipped design file cut to one restart of 40 evaluations over three distances, without the task check
    and the tolerance analysis (a few seconds)."""
    text = wfiris.design_config()
    for old, new in (
        ("restarts = 6", "restarts = 1"),
        ("max_evaluations = 6000", "max_evaluations = 40"),
        ("enabled = true", "enabled = false"),
        ("samples = 12", "samples = 0"),
        ('distances = "17:30:1"', 'distances = "18:28:5"'),
    ):
        assert old in text, old
        text = text.replace(old, new)
    return text


def test_the_shipped_design_file_is_the_clis(cli):
    assert wfiris.design_config() == cli("design", "--print-config")


def test_a_design_equals_the_clis(cli, tmp_path):
    config = tmp_path / "small.toml"
    config.write_text(small_design())
    out = tmp_path / "cli" / "designed.toml"
    said = json.loads(cli("design", "--config", config, "--out", out, "--distances-in", "21", "--trials", "1",
                          "--format", "json"))
    camera, outcome = wfiris.design(small_design())
    assert outcome["params_waves"] == said["design"]["params_waves"]
    assert outcome["evaluations"] == said["design"]["evaluations"] == 40
    assert outcome["evaluation"]["merit"] <= outcome["start"]["merit"]
    # The same design from a design file's path, and the camera the CLI wrote.
    from_file, _ = wfiris.design(config)
    written = wfiris.Camera.from_file(out)
    assert camera.to_toml() == from_file.to_toml() == written.to_toml()
    freqs = [10, 25, 40]
    np.testing.assert_array_equal(camera.mtf([18, 21.5, 28], freqs), written.mtf([18, 21.5, 28], freqs))

    # The whole run: camera file, report folder beside it, design.json's data.
    py_out = tmp_path / "py" / "designed.toml"
    report = wfiris.design_report(config, out=py_out, distances_in=[21], trials=1)
    assert pathlib.Path(report["camera_file"]) == py_out
    assert (tmp_path / "py" / "designed-report" / "design.json").is_file()
    assert (tmp_path / "py" / "designed-report" / "index.html").is_file()
    assert wfiris.Camera.from_file(py_out).to_toml() == written.to_toml()
    assert report["design"]["params_waves"] == said["design"]["params_waves"]
    assert report["comparison"] == said["comparison"]
    assert report["protocol"] == said["protocol"]


def test_bad_designs_raise(tmp_path):
    with pytest.raises(ValueError, match="design config"):
        wfiris.design("this is not = = toml")
    with pytest.raises(ValueError, match="unknown field"):
        wfiris.design(small_design() + "\n[extra]\nx = 1\n")
    with pytest.raises(ValueError):
        wfiris.design(small_design().replace('base = "traditional"', 'base = "no-such-lens"'))
    with pytest.raises(OSError, match="missing.toml"):
        wfiris.design(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="config"):
        wfiris.design(42)
    with pytest.raises(ValueError, match="trials"):
        wfiris.design_report(small_design(), out=tmp_path / "d.toml", trials=0)
    # A camera file that cannot be written is refused before the optimisation, and nothing is left behind.
    (tmp_path / "taken").mkdir()
    with pytest.raises(OSError, match="is a folder"):
        wfiris.design_report(small_design(), out=tmp_path / "taken", distances_in=[21], trials=1)
    assert not (tmp_path / "taken-report").exists()
