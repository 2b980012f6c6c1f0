"""The report's printed numbers, kept as data with their provenance.

These are transcribed from the seed report (``shared/seed``), never computed:
they are what our results are compared against.  Each constant records where
in the report it is printed and to how many digits.
"""

from __future__ import annotations

import numpy as np

#: Where the numbers come from.
PROVENANCE = {
    "EQ15_A": "Appendix Eq15 (and the code's A_hat_numeric, vpa(.,6)): 6 significant figures",
    "EQ15_B": "Appendix Eq15 (and the code's B_hat_numeric, vpa(.,6)): 6 significant figures",
    "EQ18": "Appendix Eq18: eigenvalues of Eq15's A, 4 decimals",
    "EQ19": "Appendix Eq19 / code output 'Best alpha_1: 5, alpha_2: 7.5, alpha_3: 7.3'",
    "FIG2": "Fig2 / code output of stepinfo on the best closed loop (MATLAB place, KNV)",
    "FIG5": "Code output 'Settling Time of SF vs OBS' (the code's A_aug, not Eq20)",
}

EQ15_A = np.array(
    [
        [0, 0, 0, 1, 0, 0],
        [0, 0, 0, 0, 1, 0],
        [0, 0, 0, 0, 0, 1],
        [-7.77942, -2.69827, -0.467624, 0, 0, 0],
        [1.04786, -0.225818, 0.0141864, 0, 0, 0],
        [1.35667, 0.142804, -0.355128, 0, 0, 0],
    ],
    dtype=float,
)

EQ15_B = np.array(
    [
        [0, 0, 0],
        [0, 0, 0],
        [0, 0, 0],
        [0.787374, -0.371144, -0.0838863],
        [-0.371144, 1.24289, -0.17569],
        [-0.0838863, -0.17569, 1.89847],
    ],
    dtype=float,
)

#: Eq18, imaginary parts (real parts printed as 0.0000), 4 decimals.
EQ18_IMAG = (2.7000, -2.7000, 0.8395, -0.8395, 0.6045, -0.6045)
EQ18 = np.array([complex(0.0, w) for w in EQ18_IMAG])

#: Eq19: the printed best alphas.
EQ19_ALPHA = (5.0, 7.5, 7.3)

#: Fig2: (input, output) -> (overshoot %, settling time s), MATLAB stepinfo.
FIG2 = {
    (1, 1): (0.000000, 0.770050),
    (1, 2): (0.000000, 1.476550),
    (1, 3): (0.000000, 1.877892),
    (2, 1): (0.000000, 1.765974),
    (2, 2): (0.002247, 0.757795),
    (2, 3): (0.000000, 1.352534),
    (3, 1): (0.000000, 1.358327),
    (3, 2): (0.000000, 1.878043),
    (3, 3): (0.000000, 0.757786),
}

#: Fig5 table: (input, output) -> (SF settling s, OBC settling s), 2 decimals.
FIG5 = {
    (1, 1): (0.77, 1.16),
    (1, 2): (1.48, 2.89),
    (1, 3): (1.88, 3.07),
    (2, 1): (1.77, 2.74),
    (2, 2): (0.76, 0.97),
    (2, 3): (1.35, 1.72),
    (3, 1): (1.36, 2.30),
    (3, 2): (1.88, 2.69),
    (3, 3): (0.76, 1.01),
}


def eq15_C() -> np.ndarray:
    """Eq13's output matrix C = [I 0]."""
    return np.hstack([np.eye(3), np.zeros((3, 3))])
