"""The whole ``arm-drake simulate --plant nonlinear --json`` process against a plain pydrake script, same run.

The plain script (``benchmarks/plain_pydrake_loop.py``) builds the same loop
(the scenario's design, computed here beforehand and handed over as JSON) and
simulates the same three steps with Drake loggers; ``arm-drake`` also loads the
scenario, linearizes, designs and computes the 9 pairs' metrics. The commands
run interleaved; absolute times on these machines drift by 2x within a day,
the ratio is the result.

    python benchmarks/startup.py [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import arm_drake as ad


def _gains(path: Path) -> None:
    s = ad.default_scenario()
    model = ad.linear_model(s, "drake", "equilibrium")
    sf = ad.design_controller(model, s.design).sf
    index = ad.arm_indexing(ad.MakeArmPlant(s.arm))
    path.write_text(json.dumps({
        "K": sf.K.tolist(), "G": sf.G.tolist(), "x0": model.x0.tolist(), "u0": model.u0.tolist(),
        "state_selector": index.state_selector.tolist(), "actuator_selector": index.actuator_selector.tolist(),
        "urdf": ad.make_urdf(s.arm), "gravity": s.arm.gravity, "t_final": s.simulation.t_final}))


def _once(cmd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per command (the median is printed)")
    args = ap.parse_args(argv)
    exe = shutil.which("arm-drake") or str(Path(sys.executable).with_name("arm-drake"))
    with tempfile.TemporaryDirectory() as tmp:
        gains = Path(tmp) / "gains.json"
        _gains(gains)
        rows = [
            ("plain pydrake script, loggers at 1 ms (baseline)",
             [sys.executable, str(Path(__file__).with_name("plain_pydrake_loop.py")), str(gains)]),
            ("arm-drake simulate --plant nonlinear --json", [exe, "simulate", "--plant", "nonlinear", "--json"]),
            ("python -c 'import pydrake.all' (for scale)", [sys.executable, "-c", "import pydrake.all"]),
        ]
        times = {label: [] for label, _ in rows}
        for _ in range(args.repeat):  # interleaved: a drift of the machine hits all commands alike
            for label, cmd in rows:
                times[label].append(_once(cmd))
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med[rows[0][0]]
    print(f"{'process':52s} {'median s':>9s} {'ratio':>7s}")
    for label, _ in rows:
        print(f"{label:52s} {med[label]:9.3f} {med[label] / base:7.2f}")
    print(f"ratios against the plain pydrake script; medians of {args.repeat} interleaved runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
