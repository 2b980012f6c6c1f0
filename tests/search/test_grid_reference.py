import csv

import numpy as np
import pytest

from arm_drake.config import colon_range, scenario_from_mapping
from arm_drake.errors import ConfigError, DesignError
from arm_drake.experiments.metrics import PAIRS
from arm_drake.model.linearize import eq15_model
from arm_drake.search.grid import CSV_HEADER, SearchConfig
from arm_drake.search.reference import run_search


def test_colon_range_like_matlab():
    g = colon_range(3, 5, 0.1, "x")
    assert g.size == 21 and g[0] == 3.0 and g[-1] == 5.0 and g[10] == 4.0
    assert colon_range(6, 8, 0.1, "x").size == 21
    assert colon_range(1, 1, 0.5, "x").tolist() == [1.0]
    for section, match in (
        ({"alpha2": [8, 6, 0.1]}, r"search\.alpha2: empty search range 8\.0:0\.1:6\.0; expected stop >= start"),
        ({"alpha1": [3, 5, 0]}, r"search\.alpha1: expected a step > 0, got 0"),
        ({"alpha3": [3, 5]}, r"search\.alpha3: expected \[start, stop, step\]"),
        ({"max_overshoot_pct": -1}, r"search\.max_overshoot_pct: expected a value > 0"),
        ({"alpha4": [1, 2, 0.1]}, r"search\.alpha4: unknown key"),
    ):
        with pytest.raises(ConfigError, match=match):
            scenario_from_mapping({"search": section})


def test_default_grid_is_the_reports():
    g1, g2, g3 = SearchConfig().grids()
    assert g1.size * g2.size * g3.size == 9261


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    spec = SearchConfig(alpha1=(4.6, 5.0, 0.2), alpha2=(7.1, 7.5, 0.2), alpha3=(7.1, 7.5, 0.2))
    path = tmp_path_factory.mktemp("s") / "table.csv"
    return spec, path, run_search(eq15_model(), spec, path)


def test_search_best_is_the_argmax_of_its_table(small):
    spec, path, res = small
    rows = list(csv.reader(path.open()))
    assert rows[0] == CSV_HEADER and len(rows) == 1 + 27
    data = [[float(v) for v in r] for r in rows[1:]]
    best = sorted(data, key=lambda r: (-r[3], r[4]))[0]
    assert tuple(best[:3]) == res.best.alpha
    assert res.best.count == 9 and res.meets_all
    # score = mean overshoot + mean settling over the 9 pairs
    os_ = [res.best.metrics[p].overshoot_pct for p in PAIRS]
    ts = [res.best.metrics[p].settling_time_s for p in PAIRS]
    assert res.best.score == pytest.approx(np.mean(os_) + np.mean(ts), rel=1e-12)


def test_boundary_is_reported(small):
    _, _, res = small
    # alpha1 = 5 is best here too, and it is the upper bound of the box
    assert res.best.alpha[0] == 5.0
    assert any("alpha1=5 on the upper bound" in b for b in res.on_boundary)
    assert "boundary of the search box" in res.message
    pl = res.payload()
    assert pl["on_boundary"] is True and len(pl["pairs"]) == 9 and "Tits-Yang" in pl["placement"]
    assert pl["pairs"][0].keys() == {"input", "output", "overshoot_pct", "settling_time_s", "settled"}
    assert pl["n_skipped"] == 0 and pl["skipped"] == {}


def test_interior_best_not_on_boundary():
    # A synthetic evaluator whose best lies inside the box: no boundary flag.
    from arm_drake.experiments.metrics import StepMetrics

    def fake(A, B, C, alpha, imag):
        d = float(np.sum((np.array(alpha) - np.array([4.5, 7.0, 7.0])) ** 2))
        m = StepMetrics(overshoot_pct=0.0, settling_time_s=1.0 + d, rise_time_s=None, peak=1.0, peak_time_s=0.1,
                        final_value=1.0, steady_state_error=0.0, settled=True)
        return {p: m for p in PAIRS}

    spec = SearchConfig(alpha1=(4.0, 5.0, 0.5), alpha2=(6.5, 7.5, 0.5), alpha3=(6.5, 7.5, 0.5))
    res = run_search(eq15_model(), spec, evaluate=fake)
    assert res.best.alpha == (4.5, 7.0, 7.0)
    assert res.on_boundary == [] and res.payload()["on_boundary"] is False
    assert "boundary" not in res.message


def test_no_combination_meets_spec_returns_closest():
    spec = SearchConfig(alpha1=(4.8, 5.0, 0.2), alpha2=(7.4, 7.4, 0.1), alpha3=(7.2, 7.4, 0.2),
                        max_settling_time_s=0.5)
    res = run_search(eq15_model(), spec)
    assert not res.meets_all
    assert "no combination meets the spec on all 9 pairs; the closest" in res.message
    assert 0 <= res.best.count < 9


def test_csv_written_whole_or_not_at_all(tmp_path, monkeypatch):
    import arm_drake.search.reference as S

    path = tmp_path / "t.csv"
    calls = {"n": 0}
    real = S.evaluate_exact

    def failing(*a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise RuntimeError("interrupted")
        return real(*a, **k)

    spec = SearchConfig(alpha1=(5, 5, 0.1), alpha2=(7, 7.2, 0.1), alpha3=(7, 7, 0.1))
    with pytest.raises(RuntimeError):
        run_search(eq15_model(), spec, path, evaluate=failing)
    assert list(tmp_path.iterdir()) == []


def test_reference_loop_skips_and_counts_unplaceable(eq15_model):
    from arm_drake.search.reference import evaluate_exact

    spec = SearchConfig(alpha1=(4.9, 5, 0.1), alpha2=(7, 7, 0.1), alpha3=(7.3, 7.3, 0.1))

    def evaluate(A, B, C, alpha, imag):
        if alpha[0] == 5.0:
            raise DesignError("poles: pole -5+0j is repeated 4 times; expected at most 3 (the number of inputs)")
        return evaluate_exact(A, B, C, alpha, imag=imag)

    res = run_search(eq15_model, spec, evaluate=evaluate)
    assert res.best.alpha == (4.9, 7.0, 7.3)
    assert res.skipped == {"a pole is repeated more often than there are inputs": 1}
    assert "1 combination(s) skipped, their poles cannot be placed" in res.message
