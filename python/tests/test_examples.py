"""The examples run, and the score-against-distance one reproduces `wfiris simulate`'s JSON for the same seed."""
import json
import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def test_the_score_example_reproduces_the_cli(cli, tmp_path):
    out = tmp_path / "result.json"
    subprocess.run([sys.executable, EXAMPLES / "score_vs_distance.py", "--optics", "traditional,wfc-cubic",
                    "--distances-in", "20,21.5,23", "--trials", "1", "--seed", "11", "--json", out,
                    "--out", tmp_path / "score.png"], check=True, capture_output=True)
    expected = json.loads(cli("simulate", "--optics", "traditional,wfc-cubic", "--distances-in", "20,21.5,23",
                              "--trials", "1", "--seed", "11", "--format", "json"))
    assert json.loads(out.read_text()) == expected


def test_the_enrolment_example_identifies_eyes(casia):
    done = subprocess.run([sys.executable, EXAMPLES / "enrol_and_identify.py", casia, "--eyes", "3"],
                          check=True, capture_output=True, text=True)
    assert "12 of 12 probes identified at rank 1" in done.stdout, done.stdout
