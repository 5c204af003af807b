"""Overhead and scaling of cablespace.distributed on this machine (Dask LocalCluster).

Runs the paper's reduced search (single anchors from R1, R6, R11: 120 960 arrangements,
default 11³ grid unless --divisions) three ways, alternating them --repeat times:

- ``robot.search(threads=2)``, the local reference;
- ``distributed.search`` on a LocalCluster of 2 worker processes × 1 thread;
- ``distributed.search`` on a LocalCluster of 1 worker process × 1 thread;

checks that every result equals the local one, and prints the median wall times, the
overhead (2 workers vs local), the scaling (1 worker vs 2) and the per-shard cost.

    python python/examples/distributed_bench.py --repeat 3
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import time
from typing import Any

import numpy as np

import cablespace
from cablespace import distributed

REDUCED = ["R1", "R6", "R11"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each setting (median reported)")
    ap.add_argument("--divisions", default=None, help="grid divisions (default: the config's 10)")
    ap.add_argument("--shards", type=int, default=None, help="shards (default: 4 per worker thread)")
    args = ap.parse_args()
    dd: Any = importlib.import_module("dask.distributed")  # untyped
    Client, LocalCluster = dd.Client, dd.LocalCluster

    robot = cablespace.Robot.preset("ls2n-psw")
    kw: dict[str, Any] = dict(single_candidates=REDUCED, divisions=args.divisions)
    times: dict[str, list[float]] = {"local, 2 threads": [], "dask, 2 workers × 1": [], "dask, 1 worker × 1": []}
    n_shards, tests = 1, 0
    reference = None
    clusters = {
        "dask, 2 workers × 1": LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ),
        "dask, 1 worker × 1": LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ),
    }
    clients = {name: Client(c) for name, c in clusters.items()}
    try:
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            local = robot.search(threads=2, **kw)
            times["local, 2 threads"].append(time.perf_counter() - t0)
            reference = reference or local
            for name, client in clients.items():
                client.run(lambda: None)  # workers up
                t0 = time.perf_counter()
                res = distributed.search(robot, client, shards=args.shards, progress=False, **kw)
                times[name].append(time.perf_counter() - t0)
                assert np.array_equal(res.id, local.id) and np.array_equal(res.n_feasible, local.n_feasible)
                if name.startswith("dask, 2"):
                    n_shards = res.n_shards
                    tests = res.tests
            print({k: [round(x, 2) for x in v] for k, v in times.items()}, flush=True)
    finally:
        for c in clients.values():
            c.close()
        for cl in clusters.values():
            cl.close()
    med = {k: statistics.median(v) for k, v in times.items()}
    assert reference is not None
    for k, v in med.items():
        print(f"{k:<22} {v:7.2f} s  ({reference.n_arrangements / v:,.0f} arrangements/s)")
    loc, two, one = med["local, 2 threads"], med["dask, 2 workers × 1"], med["dask, 1 worker × 1"]
    print(f"overhead, dask 2 workers vs local 2 threads: {100 * (two / loc - 1):+.1f} %")
    print(f"scaling, dask 1 worker -> 2 workers: {one / two:.2f}x")
    # Work per shard: the 2-worker runs' shard times are summed in the cluster's wall
    # (2 workers busy), so the per-shard cost is ~ wall × 2 / shards.
    per_shard = two * 2 / n_shards
    print(
        f"{n_shards} shards of {reference.n_arrangements // n_shards} arrangements: "
        f"{per_shard:.2f} s of one core each; {tests / (two * 2):.3g} tests/s per core"
    )


if __name__ == "__main__":
    main()
