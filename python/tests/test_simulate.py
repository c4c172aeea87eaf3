"""The experiment from Python returns what `wfiris simulate --format json` prints, for the same arguments."""
import json

import pytest

import wfiris


def test_simulate_equals_the_cli_for_the_same_seed(cli):
    args = dict(optics=["traditional", "wfc-cubic"], distances_in=[19, 21.5, 26], trials=2, seed=7)
    got = wfiris.simulate(**args)
    expected = json.loads(cli("simulate", "--optics", "traditional,wfc-cubic", "--distances-in", "19,21.5,26",
                              "--trials", "2", "--seed", "7", "--format", "json"))
    assert got == expected
    # Another seed is another experiment.
    assert wfiris.simulate(**{**args, "seed": 8}) != got


def test_the_design_range_is_the_clis(cli):
    # The filters are designed over the camera's design range (default the paper's 18-28 in), whatever is swept;
    # another design range is another camera.
    args = dict(optics=["wfc-cubic"], distances_in=[27], trials=1, seed=3, design_distances_in=[26, 27, 28])
    got = wfiris.simulate(**args)
    expected = json.loads(cli("simulate", "--optics", "wfc-cubic", "--distances-in", "27", "--trials", "1",
                              "--seed", "3", "--design-distances-in", "26,27,28", "--format", "json"))
    assert got == expected
    default = wfiris.simulate(optics=["wfc-cubic"], distances_in=[27], trials=1, seed=3)
    assert default == json.loads(cli("simulate", "--optics", "wfc-cubic", "--distances-in", "27", "--trials", "1",
                                     "--seed", "3", "--format", "json"))
    assert default != got


def test_a_population_equals_the_cli(cli):
    got = wfiris.simulate_population(3, optics=["traditional"], distances_in=[21.5, 24], trials=1, sources=2)
    expected = json.loads(cli("simulate", "--population", "3", "--optics", "traditional", "--distances-in",
                              "21.5,24", "--trials", "1", "--sources", "2", "--format", "json"))
    assert got == expected


def test_results_as_a_dataframe():
    pd = pytest.importorskip("pandas", reason="pandas is optional")
    result = wfiris.simulate(optics=["traditional"], distances_in=[21.5, 23], trials=1)
    df = wfiris.as_dataframe(result)
    assert isinstance(df, pd.DataFrame) and len(df) == 2


@pytest.mark.parametrize("kwargs", [
    dict(trials=0),
    dict(decode="sideways"),
    dict(optics=["no-such-camera"]),
    dict(optics=[]),
    dict(distances_in=[-3.0]),
    dict(distances_in=[float("inf")]),
    dict(sources=0),
])
def test_bad_settings_raise_value_error(kwargs):
    with pytest.raises(ValueError) as e:
        wfiris.simulate(**{"distances_in": [21.5], "trials": 1, **kwargs})
    assert "\n" not in str(e.value)


def test_a_population_needs_a_count_or_a_folder(tmp_path):
    with pytest.raises(ValueError):
        wfiris.simulate_population(1, distances_in=[21.5], trials=1)
    with pytest.raises(ValueError):
        wfiris.simulate_population(tmp_path / "missing", distances_in=[21.5], trials=1)
    with pytest.raises(ValueError):
        wfiris.simulate_population(3.5, distances_in=[21.5], trials=1)


def test_the_volume_equals_the_cli_and_follows_the_optics(cli):
    # traditional at 21.5 in on its 1/3-in sensor (a 47 mm field): the eye on the axis is recognised, one 40 mm off
    # the axis is outside the field, and at 30 in it is past the plain lens's depth of field.
    args = dict(optics=["traditional"], x_mm=[0, 40], y_mm=[0], distances_in=[21.5, 30], trials=2, impostors=2)
    got = wfiris.volume(**args)
    expected = json.loads(cli("volume", "--optics", "traditional", "--x-mm", "0,40", "--y-mm", "0",
                              "--distances-in", "21.5,30", "--trials", "2", "--impostors", "2", "--format", "json"))
    assert got == expected
    cells = {(c["x_mm"], round(c["distance_in"], 3)): c for c in got["cameras"][0]["cells"]}
    assert cells[(0, 21.5)]["recognised"] and not cells[(0, 30)]["recognised"]
    assert not cells[(40, 21.5)]["iris_inside"] and not cells[(40, 21.5)]["recognised"]
    assert got["cameras"][0]["volume_in3"] == pytest.approx(got["cell_in3"])


def test_the_volume_report_is_written_and_a_file_is_refused_before_any_work(tmp_path):
    out = tmp_path / "report"
    got = wfiris.volume(optics=["traditional"], x_mm=[0], y_mm=[0], distances_in=[21.5], trials=1, impostors=1,
                        report_dir=out)
    html = (out / "volume.html").read_text()
    assert "traditional" in html and (out / "volume-depth.png").stat().st_size > 1000
    assert got["cameras"][0]["optics"] == "traditional"
    blocker = tmp_path / "a-file"
    blocker.write_text("keep")
    with pytest.raises(ValueError, match="not a folder"):
        wfiris.volume(optics=["traditional"], x_mm=[0], y_mm=[0], distances_in=[21.5], report_dir=blocker)
    assert blocker.read_text() == "keep"


def test_a_population_volume_equals_the_cli(cli):
    # Two people at focus on the axis: each capture scored against its own enrolment, the other person's and one
    # further impostor's; recognised where FNMR at FMR 1e-3 is at most 1 %.
    got = wfiris.volume(optics=["traditional"], x_mm=[0], y_mm=[0], distances_in=[21.5], trials=1, impostors=1,
                        people=2)
    expected = json.loads(cli("volume", "--optics", "traditional", "--x-mm", "0", "--y-mm", "0", "--distances-in",
                              "21.5", "--trials", "1", "--impostors", "1", "--people", "2", "--format", "json"))
    assert got == expected
    assert got["people"] == 2 and got["criteria"] == {"fmr": 1e-3, "max_fnmr": 0.01}
    cell = got["cameras"][0]["cells"][0]
    assert len(cell["genuine"]) == 2 and cell["fnmr_at_fmr"] == 0.0 and cell["recognised"]


@pytest.mark.parametrize("kwargs", [
    dict(x_mm=[0, 5, 7]),
    dict(trials=0),
    dict(impostors=0),
    dict(people=0),
    dict(people=2, max_fnmr=2.0),
    dict(sensor="icx999"),
    dict(yaw_deg=60),
    dict(pitch_deg=float("nan")),
])
def test_bad_volume_arguments_are_value_errors(kwargs):
    with pytest.raises(ValueError):
        wfiris.volume(**{**dict(optics=["traditional"], x_mm=[0], y_mm=[0], distances_in=[21.5]), **kwargs})


def test_light_overrides_are_the_clis(cli):
    # Less light, no fall-off, a smaller well and no corneal reflection: the same run as the CLI's light flags.
    light = {"irradiance_mw_per_cm2": 0.4, "falloff": "none", "full_well_e": 8000, "read_noise_e": 20,
             "exposure_ms": 5, "quantum_efficiency": 0.2, "cornea_reflectance": 0}
    args = dict(optics=["traditional", "wfc-cubic"], distances_in=[21.5, 25], trials=2, seed=11)
    got = wfiris.simulate(**args, light=light)
    expected = json.loads(cli("simulate", "--optics", "traditional,wfc-cubic", "--distances-in", "21.5,25",
                              "--trials", "2", "--seed", "11", "--irradiance-mw-per-cm2", "0.4", "--falloff", "none",
                              "--full-well-e", "8000", "--read-noise-e", "20", "--exposure-ms", "5",
                              "--quantum-efficiency", "0.2", "--cornea-reflectance", "0", "--format", "json"))
    assert got == expected
    assert got != wfiris.simulate(**args)
    assert wfiris.simulate(**args, light={}) == wfiris.simulate(**args)
    population = dict(optics=["traditional"], distances_in=[21.5], trials=1, sources=2)
    assert wfiris.simulate_population(3, **population, light={"irradiance_mw_per_cm2": 0.2}) == json.loads(
        cli("simulate", "--population", "3", "--optics", "traditional", "--distances-in", "21.5", "--trials", "1",
            "--sources", "2", "--irradiance-mw-per-cm2", "0.2", "--format", "json"))


@pytest.mark.parametrize("light", [
    {"full_well_e": -1.0},
    {"exposure_ms": 0},
    {"irradiance_mw_per_cm2": float("nan")},
    {"falloff": "sideways"},
    {"full_well_e": "lots"},
    {"read_noise_e": True},
    {"colour": 1.0},
])
def test_bad_light_raises_value_error(light):
    with pytest.raises(ValueError) as e:
        wfiris.simulate(optics=["traditional"], distances_in=[21.5], trials=1, light=light)
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError):
        wfiris.PopulationSweep(2, optics=["traditional"], distances_in=[21.5], trials=1, light=light)


def test_the_volume_takes_the_same_light(cli):
    args = dict(optics=["traditional"], x_mm=[0], y_mm=[0], distances_in=[21.5], trials=1, impostors=1)
    got = wfiris.volume(**args, light={"cornea_reflectance": 0, "exposure_ms": 4})
    expected = json.loads(cli("volume", "--optics", "traditional", "--x-mm", "0", "--y-mm", "0", "--distances-in",
                              "21.5", "--trials", "1", "--impostors", "1", "--cornea-reflectance", "0",
                              "--exposure-ms", "4", "--format", "json"))
    assert got == expected
    assert got != wfiris.volume(**args)
    with pytest.raises(ValueError):
        wfiris.volume(**args, light={"full_well_e": 0})


def test_a_turned_head_is_the_clis(cli):
    args = dict(optics=["traditional"], x_mm=[0], y_mm=[0], distances_in=[21.5], trials=1, impostors=1)
    got = wfiris.volume(**args, yaw_deg=30, pitch_deg=-10)
    expected = json.loads(cli("volume", "--optics", "traditional", "--x-mm", "0", "--y-mm", "0", "--distances-in",
                              "21.5", "--trials", "1", "--impostors", "1", "--yaw-deg", "30", "--pitch-deg", "-10",
                              "--format", "json"))
    assert got == expected and got["yaw_deg"] == 30 and got["pitch_deg"] == -10


def test_real_eyes_in_the_face_are_the_clis(cli, casia, tmp_path):
    args = dict(optics=["traditional"], x_mm=[0], y_mm=[0], distances_in=[21.5], trials=1, impostors=1)
    # Enrolled from two captures: the first image and one of the other session.
    got = wfiris.volume(**args, eyes=str(casia), enrol_captures=2)
    expected = json.loads(cli("volume", "--optics", "traditional", "--x-mm", "0", "--y-mm", "0", "--distances-in",
                              "21.5", "--trials", "1", "--impostors", "1", "--eyes", str(casia),
                              "--enrol-captures", "2", "--format", "json"))
    assert got == expected and got["eyes"].startswith("real eyes") and got["enrol_captures"] == 2
    assert got["cameras"][0]["cells"][0]["recognised"]
    with pytest.raises(ValueError, match="enrol_captures"):
        wfiris.volume(**args, enrol_captures=0)
    # Too few eye folders for the people and impostors: a ValueError that says how many are needed.
    (tmp_path / "001").mkdir()
    with pytest.raises(ValueError, match="needs 3 eye folders"):
        wfiris.volume(**args, eyes=str(tmp_path))


def test_field_decoding_is_the_clis_and_a_bad_one_is_a_value_error(cli):
    args = dict(optics=["wfc-designed"], x_mm=[15], y_mm=[0], distances_in=[24.5], trials=1, impostors=1)
    got = wfiris.volume(**args, field_decoding="oracle")
    expected = json.loads(cli("volume", "--optics", "wfc-designed", "--x-mm", "15", "--y-mm", "0", "--distances-in",
                              "24.5", "--trials", "1", "--impostors", "1", "--field-decoding", "oracle",
                              "--format", "json"))
    assert got == expected and got["field_decoding"] == "oracle"
    with pytest.raises(ValueError, match="field_decoding"):
        wfiris.volume(**args, field_decoding="magic")
