"""wfiris against prysm, in one run: MTF agreement (issue 2's grid) and the 21-plane through-focus speed.

    python3 benches/prysm/compare.py accuracy     # needs target/release/wfiris (cargo build --release)
    python3 benches/prysm/compare.py speed        # runs the criterion bench, then prysm, and prints the ratio

Needs `pip install prysm` (0.21 was used); nothing in the test suite depends on this script or on Python.
"""

import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
DISTANCES = "18,19,20,21,21.5,22,23,24,26,28"
FREQS = "10,20,40,60,80,120"


def run_json(cmd):
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout)


def accuracy():
    worst = 0.0
    for optics in ["traditional", "wfc-cubic"]:
        ours = run_json([os.path.join(ROOT, "target/release/wfiris"), "optics", "mtf", "--optics", optics,
                         "--distances-in", DISTANCES, "--freqs-lpmm", FREQS, "--format", "json"])
        peer = run_json([sys.executable, os.path.join(HERE, "peer.py"), "mtf", "--optics", optics,
                         "--distances-in", DISTANCES, "--freqs-lpmm", FREQS])
        print(f"\n{optics}: |wfiris − prysm| of the MTF (pupil 512, Q = 2)\n")
        print("| distance (in) | W020 (waves) | " + " | ".join(f"{f} lp/mm" for f in FREQS.split(",")) + " |")
        print("|---|---|" + "---|" * len(FREQS.split(",")))
        cam_worst = 0.0
        for a, b in zip(ours["rows"], peer["rows"]):
            assert abs(a["distance_in"] - b["distance_in"]) < 1e-9
            assert abs(a["w020_waves"] - b["w020_waves"]) < 1e-6, (a["w020_waves"], b["w020_waves"])
            diffs = [abs(x - y) for x, y in zip(a["mtf"], b["mtf"])]
            cam_worst = max(cam_worst, max(diffs))
            cells = " | ".join(f"{x:.4f} / {y:.4f}" for x, y in zip(a["mtf"], b["mtf"]))
            print(f"| {a['distance_in']:g} | {a['w020_waves']:.3f} | {cells} |")
        print(f"\nlargest difference for {optics}: {cam_worst:.4f}")
        worst = max(worst, cam_worst)
    print(f"\nlargest difference overall: {worst:.4f} (limit 0.01)")
    return worst <= 0.01


def criterion_median_ms(group, name):
    path = os.path.join(ROOT, "target", "criterion", group, name, "new", "estimates.json")
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"] / 1e6


def speed():
    subprocess.run(["cargo", "bench", "-p", "wfiris-optics", "--bench", "through_focus", "--",
                    "through_focus_21/wfc-cubic"], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    ours = criterion_median_ms("through_focus_21", "wfc-cubic")
    peer = run_json([sys.executable, os.path.join(HERE, "peer.py"), "bench", "--repeats", "7"])
    theirs = peer["median_s"] * 1e3
    print(f"21-plane stack (wfc-cubic, 18:28:0.5 in), PSF + 2-D MTF per plane, pupil 512, Q = 2")
    print(f"wfiris (criterion median, both cores): {ours:.1f} ms")
    print(f"prysm  (median of 7, numpy FFT):        {theirs:.1f} ms  (runs: "
          + ", ".join(f"{t * 1e3:.0f}" for t in peer["seconds"]) + ")")
    print(f"ratio: {theirs / ours:.1f}x")
    return theirs / ours >= 10


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "accuracy"
    ok = {"accuracy": accuracy, "speed": speed}[what]()
    sys.exit(0 if ok else 1)
