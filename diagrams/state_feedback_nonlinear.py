"""State feedback u = u0 - K (x - x0) + G r, on the nonlinear plant.

Builds the diagram with arm_drake, simulates a step on each reference channel
with Drake's Simulator, and writes into --out: the graphviz export
(state_feedback_nonlinear.dot, and .svg when graphviz is installed) and the
step-response grid (state_feedback_nonlinear_steps.png/.svg).

    python diagrams/state_feedback_nonlinear.py --out out/
"""

import sys

from arm_drake.simulate import diagram_script


def main(argv=None) -> int:
    return diagram_script("sf", "nonlinear", argv, __doc__)


if __name__ == "__main__":
    sys.exit(main())
