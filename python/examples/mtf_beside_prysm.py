"""MTF through focus of a built-in camera from wfiris beside prysm's for the same pupil, from Python.

    python python/examples/mtf_beside_prysm.py [--optics wfc-cubic] [--out mtf.png]   # needs prysm (and matplotlib)

prysm's side is benches/prysm/peer.py: the cameras typed in from the paper and the pupil built with prysm from the
definitions in docs/optics.md (W020, the Seidel W040, the cubic mask), not from wfiris code.
"""
import argparse
import pathlib
import sys

import numpy as np

import wfiris

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benches" / "prysm"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--optics", default="wfc-cubic", choices=["traditional", "commercial-f8", "wfc-cubic"])
    ap.add_argument("--out", default=None, help="also draw the curves (PNG; needs matplotlib)")
    args = ap.parse_args()
    import peer  # benches/prysm/peer.py: prysm on the same camera

    distances = [18, 19, 20, 21, 21.5, 22, 23, 24, 26, 28]
    freqs = [10, 20, 40, 60]
    ours = wfiris.Camera.preset(args.optics).mtf(distances_in=distances, freqs_lpmm=freqs)
    theirs = np.array([r["mtf"] for r in peer.mtf_rows(args.optics, distances, freqs, 512, 2)])
    print(f"{args.optics}: MTF at {freqs} lp/mm, wfiris / prysm")
    for d, a, b in zip(distances, ours, theirs):
        print(f"{d:5.1f} in  " + "  ".join(f"{x:.3f}/{y:.3f}" for x, y in zip(a, b)))
    print(f"largest difference {np.abs(ours - theirs).max():.4f}")
    if args.out:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4))
        for k, f in enumerate(freqs):
            (line,) = ax.plot(distances, ours[:, k], label=f"{f} lp/mm, wfiris")
            ax.plot(distances, theirs[:, k], "o", color=line.get_color(), mfc="none", label=f"{f} lp/mm, prysm")
        ax.set_xlabel("object distance, in")
        ax.set_ylabel("MTF")
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(args.out, dpi=120)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
