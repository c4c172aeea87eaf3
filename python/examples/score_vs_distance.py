"""The paper's Figs. 12, 13 and 21 in a few lines: iris score against object distance for each camera.

    python python/examples/score_vs_distance.py [--out score.png] [--trials 10]

The numbers are `wfiris simulate --format json`'s for the same arguments and seed (python/tests/test_simulate.py
checks that); the figure needs matplotlib.
"""
import argparse

import wfiris


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="score_vs_distance.png")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=2005)
    args = ap.parse_args()
    distances = [12 + 0.5 * i for i in range(57)]  # 12–40 in, `wfiris simulate`'s default
    result = wfiris.simulate(optics=["traditional", "commercial-f8", "wfc-cubic", "wfc-designed"],
                             distances_in=distances, trials=args.trials, seed=args.seed)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for cam in result["cameras"]:
        d = [r["distance_in"] for r in cam["rows"]]
        ax.plot(d, [r["enrolled_mean"] for r in cam["rows"]], label=f"{cam['optics']} (DOF {cam['dof_in']:.1f} in)")
    ax.axhline(0.3, color="grey", linestyle=":", label="threshold")
    ax.set_xlabel("object distance, in")
    ax.set_ylabel("iris score, enrolled eye (mean)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
