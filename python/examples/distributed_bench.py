"""Overhead and scaling of cablespace.distributed on this machine (Dask LocalCluster).

Runs the paper's reduced search (single anchors from R1, R6, R11: 120 960 arrangements,
the config's 11³ grid unless --divisions) three ways, alternating them --repeat times:

- ``robot.search(threads=2)``, the local reference;
- ``distributed.search`` on a LocalCluster of 2 worker processes × 1 thread;
- ``distributed.search`` on a LocalCluster of 1 worker process × 1 thread;

checks that every result equals the local one, and prints for each the median wall time
and the median CPU time (this process plus the workers, user + system), the overhead
(2 workers against local) and the scaling (1 worker against 2), in wall time and in CPU
time. On a machine shared with other jobs only the CPU figures mean something.

    python python/examples/distributed_bench.py --repeat 3
    python python/examples/distributed_bench.py --repeat 1 --shards 168   # one chunk per shard
"""

from __future__ import annotations

import argparse
import importlib
import resource
import statistics
import time
from typing import Any

import numpy as np

import cablespace
from cablespace import distributed

REDUCED = ["R1", "R6", "R11"]


def cpu_self() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def cpu(client: Any) -> float:
    """CPU seconds of this process and of the client's workers."""
    workers: dict[str, float] = client.run(cpu_self) if client is not None else {}
    return cpu_self() + sum(workers.values())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each setting (median reported)")
    ap.add_argument("--divisions", default=None, help="grid divisions (default: the config's 10)")
    ap.add_argument("--shards", type=int, default=None, help="shards (default: 4 per worker thread)")
    args = ap.parse_args()
    dd: Any = importlib.import_module("dask.distributed")  # untyped
    robot = cablespace.Robot.preset("ls2n-psw")
    kw: dict[str, Any] = dict(single_candidates=REDUCED, divisions=args.divisions)
    names = ["local, 2 threads", "dask, 2 workers × 1", "dask, 1 worker × 1"]
    wall: dict[str, list[float]] = {k: [] for k in names}
    cpus: dict[str, list[float]] = {k: [] for k in names}
    shards: dict[str, int] = {}
    clusters = {
        names[1]: dd.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
        ),
        names[2]: dd.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
        ),
    }
    clients: dict[str, Any] = {name: dd.Client(c) for name, c in clusters.items()}
    n_arrangements = 0
    try:
        for _ in range(args.repeat):
            c0, t0 = cpu(None), time.perf_counter()
            local = robot.search(threads=2, **kw)
            wall[names[0]].append(time.perf_counter() - t0)
            cpus[names[0]].append(cpu(None) - c0)
            n_arrangements = local.n_arrangements
            for name, client in clients.items():
                c0, t0 = cpu(client), time.perf_counter()
                res = distributed.search(robot, client, shards=args.shards, progress=False, **kw)
                wall[name].append(time.perf_counter() - t0)
                cpus[name].append(cpu(client) - c0)
                shards[name] = res.n_shards
                assert np.array_equal(res.id, local.id) and np.array_equal(res.n_feasible, local.n_feasible)
            print("wall", {k: [round(x, 2) for x in v] for k, v in wall.items()}, flush=True)
            print("cpu ", {k: [round(x, 2) for x in v] for k, v in cpus.items()}, flush=True)
    finally:
        for c in clients.values():
            c.close()
        for cl in clusters.values():
            cl.close()
    w = {k: statistics.median(v) for k, v in wall.items()}
    c = {k: statistics.median(v) for k, v in cpus.items()}
    for k in names:
        sh = f", {shards[k]} shards" if k in shards else ""
        print(f"{k:<22} wall {w[k]:7.2f} s  cpu {c[k]:7.2f} s  ({n_arrangements / w[k]:,.0f} arrangements/s{sh})")
    print(
        f"overhead, dask 2 workers vs local 2 threads: wall {100 * (w[names[1]] / w[names[0]] - 1):+.1f} %, "
        f"cpu {100 * (c[names[1]] / c[names[0]] - 1):+.1f} %"
    )
    print(f"scaling, dask 1 worker -> 2 workers: wall {w[names[2]] / w[names[1]]:.2f}x")
    n = shards[names[1]]
    print(
        f"per shard ({n} shards of ~{n_arrangements // n} arrangements): "
        f"{c[names[1]] / n:.3f} CPU s; per arrangement {1e3 * c[names[1]] / n_arrangements:.3f} CPU ms"
    )


if __name__ == "__main__":
    main()
