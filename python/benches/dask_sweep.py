"""A population sweep on one process and on a Dask LocalCluster of two single-threaded workers, in one run.

    python python/benches/dask_sweep.py [--eyes 8] [--trials 2]

Prints JSON: the single-process time, the sweep's build (enrolment) time, per task grain the cluster's wall time,
the time the tasks spent computing, the overhead per task (what the two worker slots spent outside the tasks,
divided by the tasks) and the first-versus-later task time of each camera (the capture engine and decoder, built
once per worker). Every result is checked to equal the single-process one.
"""
import argparse
import json
import os
import time

import wfiris


def timed_task(sweep, camera, start, stop):
    t = time.perf_counter()
    chunk = sweep.run(camera, start, stop)
    return chunk, time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--eyes", type=int, default=8)
    ap.add_argument("--trials", type=int, default=2)
    args = ap.parse_args()
    kwargs = dict(optics=["traditional", "wfc-cubic"], distances_in=[18 + i for i in range(11)], trials=args.trials)
    out = {"eyes": args.eyes, **kwargs}
    out["captures"] = args.eyes * len(kwargs["distances_in"]) * args.trials * len(kwargs["optics"])

    t = time.perf_counter()
    single = wfiris.simulate_population(args.eyes, **kwargs)
    out["single_process_s"] = time.perf_counter() - t

    t = time.perf_counter()
    sweep = wfiris.PopulationSweep(args.eyes, **kwargs)
    out["sweep_build_s"] = time.perf_counter() - t

    # Two worker processes of one thread each (rayon inside each worker too): the machine's two cores.
    os.environ["RAYON_NUM_THREADS"] = "1"
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.run(lambda: None)  # workers up before timing
        for grain in (1, 4):
            tasks = sweep.tasks(grain)
            t = time.perf_counter()
            [remote] = client.scatter([sweep], broadcast=True, hash=False)
            futures = [client.submit(timed_task, remote, *task, pure=False) for task in tasks]
            done = client.gather(futures)
            result = sweep.finish([c for c, _ in done])
            wall = time.perf_counter() - t
            assert result == single, "the cluster's result differs from the single process'"
            compute = sum(s for _, s in done)
            out[f"grain_{grain}"] = {
                "tasks": len(tasks),
                "wall_s": wall,
                "task_compute_s": compute,
                "overhead_per_task_s": (2 * wall - compute) / len(tasks),
                "speedup_vs_single_process": out["single_process_s"] / wall,
                "task_s": [round(s, 3) for _, s in done],
            }
            del remote
    out["identical_to_single_process"] = True
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
