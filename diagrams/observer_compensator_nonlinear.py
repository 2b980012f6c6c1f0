"""Observer-based compensator (Drake LuenbergerObserver), K acting on x_hat, on the nonlinear plant.

Builds the diagram with arm_drake, simulates a step on each reference channel
with Drake's Simulator, and writes into --out: the graphviz export
(observer_compensator_nonlinear.dot, and .svg when graphviz is installed) and the
step-response grid (observer_compensator_nonlinear_steps.png/.svg).

    python diagrams/observer_compensator_nonlinear.py --out out/
"""

import sys

from arm_drake.simulate import diagram_script


def main(argv=None) -> int:
    return diagram_script("obc", "nonlinear", argv, __doc__)


if __name__ == "__main__":
    sys.exit(main())
