"""Interleaved in-process timing shared by the benchmark scripts: a drift of the machine hits every job alike."""

from __future__ import annotations

import statistics
import time


def median_times(jobs, repeat: int) -> dict:
    """Median seconds of each ``(label, job)`` over ``repeat`` rounds, the jobs interleaved within a round."""
    times = {label: [] for label, _ in jobs}
    for _ in range(repeat):
        for label, job in jobs:
            t0 = time.perf_counter()
            job()
            times[label].append(time.perf_counter() - t0)
    return {label: statistics.median(v) for label, v in times.items()}


def print_ratios(jobs, medians: dict, width: int) -> None:
    """One line per job: its median and its ratio to the first job's (the baseline)."""
    base = medians[jobs[0][0]]
    print(f"{'measurement':{width}s} {'median s':>9s} {'ratio':>7s}")
    for label, _ in jobs:
        print(f"{label:{width}s} {medians[label]:9.3f} {medians[label] / base:7.1f}")
