"""Population sweeps on a Dask cluster (dask.distributed): the same computation as ``wfiris.simulate_population``,
split into independent tasks (camera × a block of distances).

>>> from dask.distributed import Client, LocalCluster          # doctest: +SKIP
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
>>> result = wfiris.dask.simulate_population(client, 60, optics=["traditional", "wfc-cubic"], trials=2)

The result equals ``wfiris.simulate_population`` with the same arguments exactly: every capture's noise is seeded by
the sweep's seed, its distance, its eye and its trial, never by where or in which order it ran. The sweep (cameras,
settings, the enrolment's templates, and the recipe of its eyes) is sent to each worker once, with
``client.scatter(..., broadcast=True)``; a worker rebuilds the eyes from it once (synthetic eyes are rendered from
their seed; a folder of real eyes is read from its path, which every worker must be able to read). Each task sends
back only its scores. Any ``Client`` works: a ``LocalCluster``, dask-jobqueue's ``SLURMCluster``, a Kubernetes
cluster (docs/python.md).
"""

import uuid

from ._wfiris import PopulationSweep, SweepChunk  # noqa: F401

__all__ = ["simulate_population", "run_sweep"]


def _run_task(sweep, camera, start, stop):
    return sweep.run(camera, start, stop)


def run_sweep(client, sweep, distances_per_task=4):
    """Runs every task of ``sweep`` (a ``wfiris.PopulationSweep``) on ``client``'s workers; returns its result."""
    tasks = sweep.tasks(distances_per_task)
    # One copy of the sweep per worker, not one per task.
    [remote] = client.scatter([sweep], broadcast=True, hash=False)
    run = uuid.uuid4().hex[:8]
    futures = [
        client.submit(_run_task, remote, c, a, b, key=f"wfiris-sweep-{run}-{c}-{a}-{b}", pure=False)
        for c, a, b in tasks
    ]
    chunks = client.gather(futures)
    return sweep.finish(chunks)


def simulate_population(client, population, *, distances_per_task=4, **kwargs):
    """``wfiris.simulate_population(population, **kwargs)`` on ``client``'s cluster.

    The eyes are enrolled here, once, before the tasks are sent. ``distances_per_task`` sets the grain (four
    distances of one camera per task by default): each task builds its camera's capture engine and decoder again,
    about 0.5 s for a plain lens and 2.5 s for a bank3 camera on one core (docs/benchmarks.md), so tasks of one
    distance each spend much of their time on that.
    """
    return run_sweep(client, PopulationSweep(population, **kwargs), distances_per_task)
