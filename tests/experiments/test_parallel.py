"""Search blocks through any executor: identical results, validated worker counts."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from arm_drake.config import Search
from arm_drake.errors import ConfigError
from arm_drake.experiments.parallel import InlineExecutor, check_workers
from arm_drake.search.batched import run_fast_search

SPEC = Search(alpha1=[4.0, 5.0, 0.1], alpha2=[7.0, 7.5, 0.1], alpha3=[7.0, 7.5, 0.1])


def _table(res):
    return np.array([res.landscape[k] for k in sorted(res.landscape)])


def test_identical_for_any_executor_and_worker_count(eq15_model, tmp_path):
    runs = {
        "inline": run_fast_search(eq15_model, SPEC, tmp_path / "a.csv", block=64, executor=InlineExecutor()),
        "pool 1": run_fast_search(eq15_model, SPEC, tmp_path / "b.csv", block=64, workers=1),
        "pool 2": run_fast_search(eq15_model, SPEC, tmp_path / "c.csv", block=64, workers=2),
        "threads": run_fast_search(eq15_model, SPEC, tmp_path / "d.csv", block=64,
                                   executor=ThreadPoolExecutor(3)),
    }
    ref = runs["inline"]
    texts = {name: (tmp_path / f"{c}.csv").read_bytes() for name, c in zip(runs, "abcd")}
    for name, res in runs.items():
        assert res.best.alpha == ref.best.alpha, name
        assert np.array_equal(_table(res), _table(ref)), name
        assert np.array_equal(res.K, ref.K), name
        assert texts[name] == texts["inline"], name


def test_workers_validated_and_capped():
    with pytest.raises(ConfigError, match=r"--workers: expected a number of worker processes >= 1, got 0"):
        check_workers(0)
    n, note = check_workers(10_000)
    assert n >= 1 and "capped at the" in note
    assert check_workers(1) == (1, "")
