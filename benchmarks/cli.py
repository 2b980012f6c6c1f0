"""Whole-process times of the command line against plain imports, measured in the same run.

``arm-drake --help`` is compared with ``python -c 'import numpy'``, the
whole report search, ``arm-drake search --source eq15 --json`` (9261
combinations), with ``python -c 'import control'`` alone, and a refused
configuration (``simulate --set 'arm: {gravty: 1}'``, a typo, exit status 2)
with ``python -c 'import numpy, yaml'``: the configuration loads and refuses
without Drake.  Absolute times on these machines drift by 2x within a day; the
ratios are the result.

    python benchmarks/cli.py [--repeat N]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


#: The exit status each command must end with (a refusal is status 2; anything else means it timed the wrong thing).
REFUSED = 2


def _time(cmd, repeat, status=0):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        ts.append(time.perf_counter() - t0)
        if r.returncode != status:
            raise SystemExit(f"{' '.join(cmd)}: exit status {r.returncode}, expected {status}")
    return statistics.median(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per command (the median is printed)")
    args = ap.parse_args(argv)
    exe = shutil.which("arm-drake") or str(Path(sys.executable).with_name("arm-drake"))
    py = sys.executable
    rows = [
        ("python -c 'import numpy' (baseline of --help)", [py, "-c", "import numpy"]),
        ("arm-drake --help", [exe, "--help"]),
        ("python -c 'import control' (baseline of search)", [py, "-c", "import control"]),
        ("arm-drake search --source eq15 --json", [exe, "search", "--source", "eq15", "--json", "--no-progress"]),
        ("python -c 'import numpy, yaml' (baseline of a refusal)", [py, "-c", "import numpy, yaml"]),
        ("arm-drake simulate --set 'arm: {gravty: 1}' (refused)", [exe, "simulate", "--set", "arm: {gravty: 1}"]),
    ]
    status = {rows[-1][0]: REFUSED}
    times = {}
    # interleave the commands so a drift of the machine hits all of them alike
    for label, cmd in rows:
        times[label] = []
    for _ in range(args.repeat):
        for label, cmd in rows:
            times[label].append(_time(cmd, 1, status.get(label, 0)))
    med = {k: statistics.median(v) for k, v in times.items()}
    labels = [r[0] for r in rows]
    print(f"{'command':56s} {'median s':>9s} {'ratio':>7s}")
    for k, label in enumerate(labels):
        base = med[labels[k - k % 2]]
        print(f"{label:56s} {med[label]:9.3f} {med[label] / base:7.2f}")
    print(f"ratios against the baseline above each; medians of {args.repeat} interleaved runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
