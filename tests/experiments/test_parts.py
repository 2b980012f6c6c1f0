"""A part with a per-design run: registered once (its view and its run), it runs inside ``run_cases`` beside the
built-in parts, on any executor, and its columns reach the table."""

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.errors import ConfigError
from arm_drake.report.experiments import experiment_table


def _prepare(scenario, plant_kind, model, option):
    return {"scale": 2.0 if option == "double" else 1.0}


def _evaluate(entry, runs, case, job, scratch):
    entry["gain_norm"] = {"frobenius": job.prepared["gain_norm"]["scale"] * float(np.linalg.norm(case.sf.K))}


def _finish(payload, job):
    return {"gain_norm_largest": max(d["gain_norm"]["frobenius"] for d in payload["designs"])}


@pytest.fixture
def gain_norm():
    ad.register_part(ad.PartView(name="gain_norm", columns=lambda p: [("|K|_F", lambda d: d["gain_norm"]["frobenius"])]),
                     summary="the Frobenius norm of K", run=ad.PartRun(evaluate=_evaluate, prepare=_prepare,
                                                                      finish=_finish))
    ad.register_experiment(ad.Experiment(
        name="gain-norm", parts=("steps", "gain_norm"), summary="a test's",
        run=lambda ctx: ctx.run([ctx.sf("pole_placement"), ctx.sf("lqr")], steps=True, gain_norm="double")))
    yield
    ad.unregister_experiment("gain-norm")
    ad.unregister_part("gain_norm")


def test_a_registered_part_runs_on_each_design_beside_the_steps(gain_norm):
    s = ad.load_scenario(text="simulation: {t_final: 3.0}")
    result = ad.run_experiment("gain-norm", s)
    model = ad.linear_model(s, "drake", "equilibrium")
    K = {k: ad.design_state_feedback_of(model, ad.spec_for(k, s)).K for k in ("pole_placement", "lqr")}
    for d in result.payload["designs"]:
        assert d["status"] == "ok" and len(d["pairs"]) == 9  # the steps ran too
        assert d["gain_norm"]["frobenius"] == pytest.approx(2 * np.linalg.norm(K[d["name"]]), rel=1e-12)
    assert result.payload["gain_norm_largest"] == max(d["gain_norm"]["frobenius"] for d in result.payload["designs"])
    headers, rows = experiment_table(result.payload)
    assert headers[-1] == "|K|_F" and headers[1] == "pairs meeting spec"
    # the same on a process pool
    with ad.default_executor(2) as pool:
        pooled = ad.run_experiment("gain-norm", s, executor=pool)
    assert ad.to_json(pooled.payload) == ad.to_json(result.payload)


def test_a_part_without_a_run_is_refused_by_run_cases(gain_norm):
    ad.register_experiment(ad.Experiment(name="bad-parts", parts=("digital",), summary="a test's",
                                         run=lambda ctx: ctx.run([ctx.sf("pole_placement")], digital=True)))
    try:
        with pytest.raises(ConfigError, match=r"^parts: 'digital' has no per-design run; expected one of steps, "
                                              r"limits, disturbance, noise, margins, gain_norm$"):
            ad.run_experiment("bad-parts", ad.default_scenario())
    finally:
        ad.unregister_experiment("bad-parts")


def test_a_part_run_must_be_a_part_run():
    with pytest.raises(ConfigError, match=r"^part\.run: expected a PartRun, got function"):
        ad.register_part(ad.PartView(name="never_registered"), run=_evaluate)
