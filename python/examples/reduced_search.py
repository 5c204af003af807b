"""The paper's reduced search: single-cable anchors chosen from R1, R6, R11.

Ranks the 120 960 arrangements of the default robot (Métillon et al. 2021, §5) by the size
of their static workspace on the config's grid (11 × 11 × 11 points), then saves the three
plots of ``cablespace.plot`` for the best arrangement:

    python python/examples/reduced_search.py                 # the real grid: a minute or two
    python python/examples/reduced_search.py --divisions 4   # a coarse grid: seconds

Needs matplotlib (``pip install "cablespace[plot]"``). Ctrl-C stops the search.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cablespace
from cablespace import plot

REDUCED = ["R1", "R6", "R11"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", default=None, help="N or NX,NY,NZ (default: the config's 10,10,10)")
    ap.add_argument("--mode", default=None, choices=["hybrid", "platform"], help="default: the config's (hybrid)")
    ap.add_argument("--top", type=int, default=None, help="keep the K best only (faster: pruning)")
    ap.add_argument("--out", type=Path, default=Path("reduced-search"), help="folder for the plots")
    args = ap.parse_args(argv)

    robot = cablespace.Robot.preset("ls2n-psw")
    total = robot.with_set("cables.single_candidates", REDUCED).count()
    started = time.monotonic()
    last = [0.0]

    def progress(done: int, of: int) -> None:
        now = time.monotonic()
        if now - last[0] < 1.0 and done < of:
            return  # called about every 100 ms: print once a second
        last[0] = now
        rate = done / max(time.monotonic() - started, 1e-9)
        print(f"\r{done:>7}/{of} arrangements ({rate:,.0f}/s)", end="", file=sys.stderr, flush=True)

    print(f"searching {total} arrangements (singles from {', '.join(REDUCED)})", file=sys.stderr)
    result = robot.search(
        top=args.top, mode=args.mode, divisions=args.divisions, single_candidates=REDUCED, progress=progress
    )
    print(file=sys.stderr)
    print(f"{result!r}: {result.tests:,} feasibility tests in {result.wall:.1f} s on {result.threads} threads")
    print("rank      id  singles  exits (L1a L1b L2a L2b L3a L3b S1 S2)  N_S  R_S")
    singles, exits = result.names("singles"), result.names("exits")
    for i in range(min(10, len(result))):
        print(
            f"{result.rank[i]:>4} {result.id[i]:>7}  {singles[i]:<8} {exits[i]:<38}"
            f" {result.n_feasible[i]:>4}  {result.ratio[i]:.3f}"
        )

    best = int(result.id[0])
    reduced = robot.with_set("cables.single_candidates", REDUCED)
    args.out.mkdir(parents=True, exist_ok=True)
    figures = {
        "workspace.png": plot.workspace(reduced, best, mode=args.mode, divisions=args.divisions),
        "arrangement.png": plot.arrangement(reduced, best),
        "ranking_histogram.png": plot.ranking_histogram(result),
    }
    for name, fig in figures.items():
        fig.savefig(args.out / name, dpi=120, bbox_inches="tight")
        print(f"saved {args.out / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
