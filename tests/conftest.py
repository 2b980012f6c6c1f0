import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
import pytest

from arm_drake.parameters import default_config


@pytest.fixture(scope="session")
def cfg():
    return default_config()


def rel_err(x, y):
    """Largest elementwise difference relative to the largest magnitude of y."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return float(np.max(np.abs(x - y)) / max(np.max(np.abs(y)), 1e-300))
