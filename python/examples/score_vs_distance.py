"""The paper's Figs. 12, 13 and 21 in a few lines: iris score against object distance for each camera.

    python python/examples/score_vs_distance.py [--out score.png] [--trials 10] [--json result.json]

The numbers are `wfiris simulate --format json`'s for the same cameras, distances, trials and seed
(python/tests/test_examples.py runs this script and checks that); the figure needs matplotlib.
"""
import argparse
import json

import wfiris


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="score_vs_distance.png")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=2005)
    ap.add_argument("--optics", default="traditional,commercial-f8,wfc-cubic,wfc-designed")
    ap.add_argument("--distances-in", default=None, help="comma-separated (default 12–40 in every 0.5 in)")
    ap.add_argument("--json", default=None, help="also write the result as JSON here")
    args = ap.parse_args()
    distances = ([float(d) for d in args.distances_in.split(",")] if args.distances_in
                 else [12 + 0.5 * i for i in range(57)])  # 12–40 in, `wfiris simulate`'s default
    result = wfiris.simulate(optics=args.optics.split(","), distances_in=distances, trials=args.trials,
                             seed=args.seed)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f)

    try:
        import matplotlib
    except ImportError:
        print("matplotlib is not installed: no figure (pip install matplotlib)")
        return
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
