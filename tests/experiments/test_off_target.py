"""A pair that settles away from its target says so, in one wording: the JSON's ``settling``, the tables and
the figure (the settling band is about where a response ends, which friction can leave short of the
target)."""

import json

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.cli import main
from arm_drake.experiments.metrics import NOT_SETTLED, OFF_TARGET, settling_cell, settling_verdict

FRICTION = "arm: {drivetrain: {coulomb_friction_Nm: [0.5, 0.5, 0.5]}}"


def test_the_verdict_reads_the_settling_and_the_final_error():
    assert settling_verdict(True, 1.9, 2.0) == "settled"
    assert settling_verdict(True, 2.1, 2.0) == OFF_TARGET
    assert settling_verdict(False, 0.0, 2.0) == NOT_SETTLED
    pair = {"settled": True, "settling_time_s": 2.53, "final_error_pct": 5.1, "settling": OFF_TARGET}
    assert settling_cell(pair) == f"2.53 s, {OFF_TARGET} (5.1 % off)"


@pytest.fixture(scope="module")
def rough(tmp_path_factory):
    out = tmp_path_factory.mktemp("simulate")
    return out, ad.load_scenario(text=FRICTION)


def test_simulate_says_which_pairs_settled_off_target(rough, capsys):
    out, s = rough
    assert main(["simulate", "--plant", "nonlinear", "--set", FRICTION, "--json"]) == 0
    pairs = json.loads(capsys.readouterr().out)["pairs"]
    step = s.simulation.nonlinear_step
    res = ad.simulate_steps(ad.build_for(s, "sf", "nonlinear"), s)
    for p in pairs:
        run = res.runs[p["input"] - 1]
        target = step if p["input"] == p["output"] else 0.0
        error_pct = 100 * abs(run.y[p["output"] - 1, -1] - target) / step  # from the run itself
        assert p["final_error_pct"] == pytest.approx(error_pct, rel=1e-9)
        expected = NOT_SETTLED if not p["settled"] else (OFF_TARGET if error_pct > 2.0 else "settled")
        assert p["settling"] == expected
    off = [p for p in pairs if p["settling"] == OFF_TARGET]
    assert off and all(p["settling_time_s"] is not None for p in off)
    assert main(["simulate", "--plant", "nonlinear", "--set", FRICTION, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.count(OFF_TARGET) == len(off)
    svg = (out / "state_feedback_nonlinear" / "state_feedback_nonlinear_steps.svg").read_text()
    assert svg.count(OFF_TARGET) == len(off) and "inf" not in svg.replace("info", "")
    assert np.isfinite([p["final_error_pct"] for p in pairs]).all()


def test_a_wider_target_band_takes_the_verdict_back(rough):
    _, s = rough
    wide = ad.load_scenario(text=[FRICTION, "search: {max_final_error_pct: 50}"])
    pairs = ad.simulate_steps(ad.build_for(wide, "sf", "nonlinear"), wide).payload()["pairs"]
    assert all(p["settling"] != OFF_TARGET for p in pairs)


def test_a_bad_target_band_is_refused():
    with pytest.raises(ad.ConfigError, match=r"search\.max_final_error_pct: expected"):
        ad.load_scenario(text="search: {max_final_error_pct: 0}")


def test_a_robustness_sample_says_it_in_the_same_words(capsys):
    """``robustness --sample K``: a perturbed arm settles off its target (the report's spec does not count it)."""
    assert main(["robustness", "--sample", "3", "--json"]) == 0
    pairs = json.loads(capsys.readouterr().out)["designs"][0]["pairs"]
    for p in pairs:
        assert p["final_error_pct"] == pytest.approx(100 * p["steady_state_error"])
        assert p["settling"] == settling_verdict(p["settled"], p["final_error_pct"], 2.0)
    assert any(p["settling"] == OFF_TARGET for p in pairs)
    assert main(["robustness", "--sample", "3"]) == 0
    assert capsys.readouterr().out.count(OFF_TARGET) == sum(p["settling"] == OFF_TARGET for p in pairs)
