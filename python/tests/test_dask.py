"""A population sweep split into tasks: on a Dask LocalCluster of 2 workers it equals the single-process run."""
import pickle

import pytest

import wfiris

ARGS = dict(optics=["traditional", "wfc-cubic"], distances_in=[18, 21.5, 27], trials=1, sources=2, seed=3)


@pytest.fixture(scope="module")
def expected():
    return wfiris.simulate_population(3, **ARGS)


def test_tasks_run_in_any_order_give_the_single_process_result(expected):
    sweep = wfiris.PopulationSweep(3, **ARGS)
    tasks = sweep.tasks(2)
    assert tasks == [(0, 0, 2), (0, 2, 3), (1, 0, 2), (1, 2, 3)]
    chunks = [sweep.run(*t) for t in reversed(tasks)]
    assert sweep.finish(chunks) == expected
    # A missing or repeated chunk is an error, not a result.
    with pytest.raises(ValueError):
        sweep.finish(chunks[1:])
    with pytest.raises(ValueError):
        sweep.finish(chunks + chunks[:1])


def test_a_pickled_sweep_and_chunks_are_the_same_exactly(expected):
    sweep = wfiris.PopulationSweep(3, **ARGS)
    restored = pickle.loads(pickle.dumps(sweep))
    assert restored.to_bytes() == sweep.to_bytes()
    chunks = [pickle.loads(pickle.dumps(restored.run(*t))) for t in sweep.tasks(1)]
    assert sweep.finish(chunks) == expected
    data = chunks[0].to_bytes()
    assert wfiris.SweepChunk.from_bytes(data).to_bytes() == data
    for bad in (data[:-8], data[:-3], b"", b"WFSWEEP1" + b"\xff" * 64):
        with pytest.raises(ValueError):
            wfiris.SweepChunk.from_bytes(bad)
    with pytest.raises(ValueError):
        wfiris.PopulationSweep.from_bytes(b"{not json")


def test_bad_tasks_are_refused():
    sweep = wfiris.PopulationSweep(2, optics=["traditional"], distances_in=[21.5], trials=1, sources=1)
    for bad in [(1, 0, 1), (0, 0, 2), (0, 1, 1)]:
        with pytest.raises(ValueError):
            sweep.run(*bad)
    with pytest.raises(ValueError):
        sweep.tasks(0)


def test_a_local_cluster_of_two_workers_gives_the_single_process_result(expected):
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] is optional")
    import wfiris.dask

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        got = wfiris.dask.simulate_population(client, 3, distances_per_task=1, **ARGS)
    assert got == expected
