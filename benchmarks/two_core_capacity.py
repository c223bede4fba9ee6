"""Benchmark (the local cluster's target): what two processes get from this machine's cores, without Dask.

Fits case I seeds one after another in this process, then the same number of fits in each of two forked
children at once (every process has the same built problem, as the local cluster's forked workers do), and
prints each repetition's throughput ratio (fits per second of the pair over one process alone) and the median
CPU time of a fit in each. A ratio of 2 is what a perfect two-core machine gives; on a shared host it is less
and varies. The local cluster's wall / serial ratio cannot be better than 1 / (this ratio) plus Dask's fixed
costs over the serial time.

    PYTHONPATH=. python benchmarks/two_core_capacity.py [--fits 30] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

from ggfit import campaign


def _cpu_per_fit(fits) -> list[float]:
    return [float(campaign.fit_row(f)["cpu_s"]) for f in fits]


def _in_children(groups) -> list[float]:
    """Fit each group in its own forked child, all at once; each child's median CPU s a fit."""
    children = []
    for group in groups:
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(read)
            os.write(write, repr(statistics.median(_cpu_per_fit(group))).encode())
            os._exit(0)
        os.close(write)
        children.append((pid, read))
    medians = []
    for pid, read in children:
        os.waitpid(pid, 0)
        medians.append(float(os.read(read, 64)))
        os.close(read)
    return medians


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fits", type=int, default=30, help="fits per process per repetition")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if not hasattr(os, "fork"):
        sys.exit("two_core_capacity: needs os.fork (Linux, macOS)")
    n = args.fits
    fits = campaign.CampaignSpec(seeds=tuple(range(1, 2 * n + 2)), count=100).fits()
    campaign.fit_row(fits[0])  # the pilot: truth, built problem and the others' start, inherited by the children
    ratios = []
    print(f"{n} case I fits (100 observations, from the pilot estimate) per process; {os.cpu_count()} CPUs")
    for rep in range(args.repeats):
        start = time.perf_counter()
        alone = statistics.median(_cpu_per_fit(fits[1:n + 1]))
        one = time.perf_counter() - start
        start = time.perf_counter()
        pair = _in_children([fits[1:n + 1], fits[n + 1:2 * n + 1]])
        two = time.perf_counter() - start
        ratios.append((2 * n / two) / (n / one))
        print(f"{rep + 1}: alone {one:.2f} s ({alone:.4f} CPU s a fit); two at once {two:.2f} s "
              f"({pair[0]:.4f}, {pair[1]:.4f} CPU s a fit); throughput ratio {ratios[-1]:.2f}")
    print(f"throughput of two processes over one: median {statistics.median(ratios):.2f} "
          f"(range {min(ratios):.2f}-{max(ratios):.2f}; 2.00 is two whole cores)")


if __name__ == "__main__":
    main()
