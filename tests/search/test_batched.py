import re

import control
import numpy as np
import pytest
from scipy.optimize import brentq

from arm_drake.design.placement import pole_imaginary_parts, report_poles
from arm_drake.experiments.metrics import PAIRS
from arm_drake.model import report_data
from arm_drake.model.linearize import eq15_model, linear_model
from arm_drake.search.batched import (
    exact_metrics_batch,
    place_yt_batch,
    run_fast_search,
)
from arm_drake.search.grid import SearchConfig
from arm_drake.search.reference import (
    evaluate_exact,
    evaluate_straightforward,
    run_search,
)

SETTLING_TOL_S = 1e-4
OVERSHOOT_TOL_PP = 1e-4

MODEL = eq15_model()
A, B, C = MODEL.A, MODEL.B, MODEL.C
W = pole_imaginary_parts(A)


def _fast(alphas, **kw):
    alphas = np.atleast_2d(np.asarray(alphas, dtype=float))
    K, conv = place_yt_batch(A, B, -alphas - 1j * W)
    return K, conv, exact_metrics_batch(A, B, C, K, **kw)


def test_batched_placement_is_scipys_tits_yang():
    rng = np.random.default_rng(5)
    alphas = np.vstack([report_data.EQ19_ALPHA, [3.0, 6.0, 6.0], [5.0, 8.0, 8.0], [4.0, 7.0, 7.0],
                        np.column_stack([rng.uniform(3, 5, 20), rng.uniform(6, 8, 20), rng.uniform(6, 8, 20)])])
    K, conv, _ = _fast(alphas)
    assert conv.all()
    for a, k in zip(alphas, K):
        ref = np.asarray(control.place(A, B, report_poles(a, W)))
        assert np.max(np.abs(k - ref)) / np.max(np.abs(ref)) < 1e-6, a


def _compare(alpha):
    _, _, bm = _fast([alpha])
    loop = evaluate_straightforward(A, B, C, tuple(alpha), imag=W)
    for (i, j) in PAIRS:
        assert abs(bm.settling[0, i - 1, j - 1] - loop[(i, j)].settling_time_s) < SETTLING_TOL_S, (alpha, i, j)
        assert abs(bm.overshoot[0, i - 1, j - 1] - loop[(i, j)].overshoot_pct) < OVERSHOOT_TOL_PP, (alpha, i, j)
    return bm, loop


@pytest.mark.parametrize("seed", [0, 1])
def test_fast_path_agrees_with_the_straightforward_loop(seed):
    rng = np.random.default_rng(seed)
    grid = SearchConfig().grids()
    for _ in range(6):
        _compare([float(rng.choice(g)) for g in grid])


@pytest.mark.parametrize("alpha", [(3.8, 7.0, 8.0), (4.5, 7.6, 6.1)])
def test_grazing_band_exits(alpha):
    # combinations whose last exit from the 2 % band lies between grid samples
    # (found by benchmarks/search.py before graze detection existed)
    _compare(alpha)


def test_near_the_spec_boundary():
    # alpha1 such that the slowest pair settles in exactly 3 s: the spec decision
    # there must be the loop's.
    def worst(a1):
        m = evaluate_exact(A, B, C, (a1, 7.0, 7.0), imag=W)
        return max(v.settling_time_s for v in m.values()) - 3.0

    a1 = brentq(worst, 1.0, 4.0, xtol=1e-10)
    for a in (a1 - 1e-4, a1 + 1e-4):
        bm, loop = _compare((a, 7.0, 7.0))
        fast_meets = bool(np.all(bm.settling[0] <= 3.0))
        loop_meets = all(v.settling_time_s <= 3.0 for v in loop.values())
        assert fast_meets == loop_meets
    assert not np.all(_fast([(a1 - 1e-4, 7.0, 7.0)])[2].settling[0] <= 3.0)
    assert np.all(_fast([(a1 + 1e-4, 7.0, 7.0)])[2].settling[0] <= 3.0)


def test_slow_pair_beyond_a_fixed_window_is_not_an_artefact():
    alpha = (0.3, 7.0, 7.0)  # a mode decaying at 0.3 1/s: settles after ~13 s
    fixed = evaluate_straightforward(A, B, C, alpha, imag=W, horizon=10.0)
    assert any(not v.settled for v in fixed.values())  # a 10 s window cannot say
    long = evaluate_straightforward(A, B, C, alpha, imag=W)  # horizon from the slowest mode
    _, _, bm = _fast([alpha])
    assert bm.settled.all()
    for (i, j) in PAIRS:
        assert abs(bm.settling[0, i - 1, j - 1] - long[(i, j)].settling_time_s) < SETTLING_TOL_S
    assert np.max(bm.settling) > 10.0


def test_too_short_a_horizon_is_extended():
    alphas = [(3.0, 6.0, 6.0), report_data.EQ19_ALPHA]
    _, _, ref = _fast(alphas)
    _, _, short = _fast(alphas, horizon_factor=0.3)
    assert short.settled.all()
    assert np.allclose(short.settling, ref.settling, atol=1e-9)
    assert np.allclose(short.overshoot, ref.overshoot, atol=1e-9)
    # with no room to extend, it says so instead of reporting a window artefact
    _, _, none = _fast(alphas, horizon_factor=0.3, max_doublings=0)
    assert not none.settled.all()


def test_result_does_not_depend_on_workers(tmp_path):
    spec = SearchConfig(alpha1=(4.0, 5.0, 0.25), alpha2=(6.0, 8.0, 0.5), alpha3=(6.0, 8.0, 0.5))
    r1 = run_fast_search(MODEL, spec, tmp_path / "w1.csv", workers=1, block=7)
    r2 = run_fast_search(MODEL, spec, tmp_path / "w2.csv", workers=2, block=16)
    assert (tmp_path / "w1.csv").read_bytes() == (tmp_path / "w2.csv").read_bytes()
    assert r1.best.alpha == r2.best.alpha and r1.best.score == r2.best.score


def test_fast_search_equals_loop_search():
    spec = SearchConfig(alpha1=(4.6, 5.0, 0.2), alpha2=(7.1, 7.5, 0.2), alpha3=(7.1, 7.5, 0.2))
    fast = run_fast_search(MODEL, spec, workers=1)
    slow = run_search(MODEL, spec)
    assert fast.best.alpha == slow.best.alpha and fast.best.count == slow.best.count
    assert fast.best.score == pytest.approx(slow.best.score, abs=1e-6)
    assert fast.on_boundary == slow.on_boundary
    for a, (count, score) in slow.landscape.items():
        assert fast.landscape[a][0] == count
        assert fast.landscape[a][1] == pytest.approx(score, abs=1e-6)


def test_real_open_loop_modes_get_a_deliberate_pattern(cfg):
    # At the equilibrium two modes are real (imaginary parts (w, 0, 0)).  Their poles
    # are -alpha and -1.5 alpha, so where alpha2 = alpha3 a pole appears twice (placeable
    # with 3 inputs), never four times; the batched path places them with scipy and
    # agrees with the straightforward loop (control.place), skipping nothing.
    eq = linear_model(cfg, "drake", "equilibrium")
    imag = pole_imaginary_parts(eq.A)
    assert imag[0] > 0 and imag[1] == imag[2] == 0
    assert np.allclose(report_poles((5, 7, 7), imag)[2:], [-7, -10.5, -7, -10.5])
    spec = SearchConfig(alpha1=(4.5, 5, 0.5), alpha2=(6.8, 7.2, 0.2), alpha3=(7.0, 7.2, 0.2))
    fast = run_fast_search(eq, spec, workers=1)
    slow = run_search(eq, spec)
    assert fast.skipped == slow.skipped == {}
    assert fast.best.alpha == slow.best.alpha
    for k in fast.landscape:
        assert fast.landscape[k][0] == slow.landscape[k][0], k
        assert abs(fast.landscape[k][1] - slow.landscape[k][1]) < 1e-6, k
    assert np.allclose(np.sort_complex(np.linalg.eigvals(eq.A - eq.B @ fast.K)), np.sort_complex(fast.poles))


def test_unplaceable_combinations_are_skipped_counted_and_reported(eq15_model, monkeypatch, tmp_path):
    import arm_drake.search.batched as bt
    from arm_drake.errors import DesignError

    spec = SearchConfig(alpha1=(4.8, 5, 0.1), alpha2=(7, 7.1, 0.1), alpha3=(7.3, 7.3, 0.1))
    real_block, real_exact = bt.evaluate_block, bt._exact

    def block(*a, **k):  # the batched path gives up on alpha2 = 7.1 ...
        alphas, os_, ts, ok, conv, text = real_block(*a, **k)
        return alphas, os_, ts, ok & (alphas[:, 1] != 7.1), conv, None

    def exact(A, B, C, alpha, imag, placement="robust"):  # ... and the exact path cannot place it
        if alpha[1] == 7.1:
            raise DesignError(f"poles: pole {-alpha[1]:.6g} is repeated 4 times; expected at most 3")
        return real_exact(A, B, C, alpha, imag, placement)

    monkeypatch.setattr(bt, "evaluate_block", block)
    monkeypatch.setattr(bt, "_exact", exact)
    res = bt.run_fast_search(eq15_model, spec, tmp_path / "t.csv", workers=1)
    assert res.skipped == {"a pole is repeated more often than there are inputs": 3}
    assert res.best.alpha[1] == 7.0 and "3 combination(s) skipped" in res.message
    assert res.payload()["n_skipped"] == 3
    rows = (tmp_path / "t.csv").read_text().splitlines()[1:]
    assert sum("nan" in r for r in rows) == 3 and len(rows) == 6

    monkeypatch.setattr(bt, "_exact", lambda *a: (_ for _ in ()).throw(DesignError("poles: cannot")))
    monkeypatch.setattr(bt, "evaluate_block", lambda *a, **k: (lambda r: (r[0], r[1], r[2], r[3] & False, r[4], None))(
        real_block(*a, **k)))
    with pytest.raises(DesignError, match=r"search: no combination could be evaluated; 6 combination\(s\) skipped"):
        bt.run_fast_search(eq15_model, spec, workers=1)


# scipy's own TestPlacePoles.test_complex data (scipy/signal/tests/test_ltisys.py): the
# cases made only of complex pairs, the batched placement's domain
_SCIPY_A = np.array([-2148, -2902, -2267, -598, -1722, -1829, -165, -283, -2546, -167, -754, -2285, -543, -1700,
                     -584, -2978, -925, -1300, -1583, -984, -386, -2650, -764, -897, -517, -1598, 2, -1709, -291,
                     -338, -153, -1804, -1106, -1168, -867, -2297], float).reshape(6, 6)
_SCIPY_B = np.array([-108, -374, -524, -1285, -1232, -161, -1204, -672, -637, -15, -483, -23, -931, -780, -1245,
                     -1129, -1290, -1502, -952, -1374, -62, -964, -930, -939, -792, -756, -1437, -491, -1543,
                     -686], float).reshape(6, 5)


def _scipy_cases():
    big_A = np.ones((11, 11)) - np.eye(11)
    big_B = np.ones((11, 10)) - np.diag([1] * 10, 1)[:, 1:]
    big_A[:6, :6] = _SCIPY_A
    big_B[:6, :5] = _SCIPY_B
    yield "6x6, 5 inputs", _SCIPY_A, _SCIPY_B, np.array([-25 - 29j, 31 - 42j, 33 - 41j])
    yield "10x10, 9 inputs", big_A[:-1, :-1], big_B[:-1, :-1], np.array([-10 - 10j, -20 - 20j, -30 - 30j,
                                                                         -40 - 40j, -50 - 50j])


@pytest.mark.parametrize("case", list(_scipy_cases()), ids=lambda c: c[0])
def test_scipy_complex_cases_are_placed_by_scipy_or_match_it(case):
    # On these cases the batched shortcut (complement plane from the inverse) leaves
    # scipy's path: it must say so (valid False) so the caller takes scipy itself;
    # where it says valid, its gain must be scipy's.
    import warnings

    from scipy.signal import place_poles

    _, A, B, neg = case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = place_poles(A, B, np.concatenate([neg, neg.conj()]), method="YT").gain_matrix
    K, conv, valid = place_yt_batch(A, B, neg[None], return_valid=True)
    rel = np.max(np.abs(K[0] - ref)) / np.max(np.abs(ref))
    assert valid[0] == (rel < 1e-6), rel
    assert not valid[0]  # both cases sit where the shortcut differs (1-2.5 %): flagged


def test_outside_the_domain_is_refused_or_flagged(eq15_model):
    A, B = eq15_model.A, eq15_model.B
    with pytest.raises(ValueError, match=r"full column rank m < n"):
        place_yt_batch(A, np.hstack([B[:, :2], B[:, :1]]), np.array([[-5 - 2j, -6 - 1j, -7 - 0.5j]]))
    with pytest.raises(ValueError, match=r"full column rank m < n"):
        place_yt_batch(A, np.eye(6), np.array([[-5 - 2j, -6 - 1j, -7 - 0.5j]]))
    # a repeated pair: one kernel for two pairs
    _, _, valid = place_yt_batch(A, B, np.array([[-5 - 2j, -6 - 1j, -6 - 1j], [-5 - 2j, -6 - 1j, -7 - 1j]]),
                                 return_valid=True)
    assert valid.tolist() == [False, True]


def test_large_grids_need_asking_and_long_ones_say_how_long(eq15_model, monkeypatch, caplog):
    import logging

    import arm_drake.search as S
    import arm_drake.search.batched as bt
    from arm_drake.errors import ConfigError

    huge = SearchConfig(alpha1=(3, 5, 0.01), alpha2=(6, 8, 0.005), alpha3=(6, 8, 0.005))
    with pytest.raises(ConfigError, match=r"search: 32321001 combinations \(a CSV of about 6\.5 GB\) is above the "
                                          r"1000000 run without asking; expected coarser search steps, or --allow-large"):
        S.search(eq15_model, huge)
    assert S.check_size(huge, allow_large=True) == 32321001
    monkeypatch.setattr(bt, "ETA_NOTE_COMBINATIONS", 10)
    monkeypatch.setattr(bt, "ETA_NOTE_AFTER_S", 0.0)
    spec = SearchConfig(alpha1=(4.5, 5, 0.1), alpha2=(7, 7.5, 0.1), alpha3=(7, 7.5, 0.1))
    with caplog.at_level(logging.INFO, logger="arm_drake"):
        bt.run_fast_search(eq15_model, spec, workers=1, block=32)
    notes = [r.getMessage() for r in caplog.records]
    assert len(notes) == 1 and re.match(r"search: 216 combinations; \d+ done in \d+ s, about \d+ s more", notes[0])


def test_decoupled_search_equals_the_straightforward_one_and_its_best_is_the_corner(eq15_model, cfg):
    """With each pair on its own joint the off-diagonal pairs are zero and each diagonal pair depends on its
    own alpha only, faster and less overshooting as alpha grows: the best is the box's largest alphas."""
    import dataclasses

    from arm_drake.search import search

    spec = dataclasses.replace(cfg.search, placement="decoupling", alpha1=[4.0, 5.0, 0.5], alpha2=[6.0, 8.0, 1.0],
                               alpha3=[6.0, 8.0, 1.0])
    fast = search(eq15_model, spec, workers=1)
    slow = search(eq15_model, spec, fast=False)
    assert fast.best.alpha == slow.best.alpha == (5.0, 8.0, 8.0)
    assert fast.best.count == 9 and "decoupling" in fast.placement
    assert np.allclose(fast.best.overshoot, slow.best.overshoot, atol=1e-7)
    assert np.allclose(fast.best.settling, slow.best.settling, atol=1e-6)
    off = [k for k, p in enumerate(PAIRS) if p[0] != p[1]]
    assert np.all(np.asarray(fast.best.overshoot)[off] == 0) and np.all(np.asarray(fast.best.settling)[off] == 0)
    # every other combination scores worse than the corner
    for alpha, (count, score) in fast.landscape.items():
        assert count == 9 and (alpha == (5.0, 8.0, 8.0) or score > fast.best.score), alpha


def test_a_repeated_pole_with_independent_modes_is_one_mode_in_the_modal_sum(cfg):
    """Decoupled joints 2 and 3 with the same real poles (the equilibrium model): their cross channels are zero
    (before the modes were merged, arbitrary eigenvectors of the repeated pole gave a 1 s 'settling time')."""
    import arm_drake.search.batched as bt
    from arm_drake.design.decoupling import decoupling_gains
    from arm_drake.experiments.metrics import exact_step_metrics
    from arm_drake.model.linearize import linear_model

    m = linear_model(cfg, "drake", "equilibrium")
    A, B, C = (np.asarray(v) for v in (m.A, m.B, m.C))
    imag = pole_imaginary_parts(A)
    K = decoupling_gains(A, B, np.array([[5.0, 8.0, 8.0]]), imag)
    bm = bt.exact_metrics_batch(A, B, C, K)
    Acl = A - B @ K[0]
    from arm_drake.design.placement import prescaler

    ex = exact_step_metrics(Acl, B @ prescaler(Acl, B, C), C, np.eye(3))
    for k, p in enumerate(PAIRS):
        assert abs(bm.settling.reshape(-1, 9)[0, k] - ex[p].settling_time_s) < 1e-6, p
        assert abs(bm.overshoot.reshape(-1, 9)[0, k] - ex[p].overshoot_pct) < 1e-6, p
