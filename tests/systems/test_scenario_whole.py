"""One scenario applied whole: sampling wraps any kind's controller, the observer forms run every kind as
itself or refuse it, the implementation section reaches every command that runs a loop (or is refused),
and the built-in kinds cannot be replaced."""

import dataclasses

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.config.schema import Implementation

SAMPLED_20HZ = "implementation: {sample_period_s: 0.05, velocity_source: difference, encoder_counts_per_rev: 64}"


@pytest.fixture(scope="module")
def nominal():
    s = ad.default_scenario()
    model = ad.linear_model(s, "drake", "equilibrium")
    return s, model


def test_a_20_hz_simulate_on_the_nonlinear_arm_is_the_digital_experiments_20_hz_run():
    s = ad.load_scenario(text="implementation: {sample_period_s: 0.05, velocity_source: difference}\n"
                              "arm: {effort_limits: null}")
    cd = ad.build_for(s, "sf", "nonlinear")
    assert cd.name == "sampled_state_feedback_nonlinear" and cd.sample_period_s == 0.05
    simulated = ad.simulate_steps(cd, s).payload()["pairs"]
    d = ad.load_scenario(text="digital: {sample_rates_hz: [20.0], velocity_sources: [difference], "
                              "designs: [pole_placement]}\narm: {effort_limits: null}")
    run = next(r for r in ad.run_experiment("digital", d).payload["runs"]
               if r["sample_rate_hz"] == 20.0 and r["delay_samples"] == 0)
    from arm_drake.experiments.metrics import count_meeting_spec

    assert run["n_meeting_spec"] == count_meeting_spec(simulated, s.search)
    assert run["max_overshoot_pct"] == pytest.approx(max(p["overshoot_pct"] for p in simulated), rel=1e-12)


def test_a_sampled_runs_torque_is_the_held_torque_piecewise_constant_between_samples(nominal):
    s, model = nominal
    T = 0.05
    sf = ad.design_controller(model, s.design).sf
    im = Implementation(sample_period_s=T, velocity_source="difference", encoder_counts_per_rev=64)
    cd = ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=s.arm, implementation=im)
    run = ad.simulate_steps(cd, s).runs[0]
    k = np.floor(run.t / T + 1e-9).astype(int)
    jumps = 0
    for sample in range(int(k.max()) + 1):
        block = run.u[:, k == sample]
        assert np.ptp(block, axis=1).max() == 0.0  # constant within the sample
        jumps += sample > 0 and not np.array_equal(block[:, 0], run.u[:, k == sample - 1][:, 0])
    assert jumps > 10  # and it changes at the samples
    # the continuous law on the same states is not what the plant received (the 3.8 N m of the issue)
    law = cd.loop.u0[:, None] + (sf.G @ run.r) - sf.K @ (run.x - cd.loop.x0[:, None])
    assert np.abs(law - run.u).max() > 0.5
    # with ideal velocities and exact angles the held torque is the law at the sample instant
    ideal = ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=s.arm,
                                     implementation=Implementation(sample_period_s=T))
    r2 = ad.simulate_steps(ideal, s).runs[0]
    at = np.searchsorted(r2.t, np.arange(0, 1.0, T) - 1e-9)
    law_at = ideal.loop.u0[:, None] + sf.G @ r2.r[:, at] - sf.K @ (r2.x[:, at] - ideal.loop.x0[:, None])
    assert np.abs(law_at - r2.u[:, at]).max() < 1e-9


@pytest.mark.parametrize("kind", ["gravity_compensated", "gain_scheduled", "computed_torque"])
def test_sampling_wraps_a_model_based_kinds_own_controller(nominal, kind):
    s, model = nominal
    sf = ad.design_state_feedback_of(model, ad.spec_for(kind, s))
    im = Implementation(sample_period_s=0.002)
    cd = ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=s.arm, implementation=im)
    assert cd.name == f"sampled_{kind}_nonlinear"
    fast = ad.simulate_steps(cd, s)
    continuous = ad.simulate_steps(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=s.arm), s)
    pp = ad.design_controller(model, s.design).sf
    affine = ad.simulate_steps(ad.MakeClosedLoopDiagram(model, pp, plant="nonlinear", arm=s.arm,
                                                        implementation=im), s)
    # at 500 Hz the sampled law is the kind's continuous one to a small fraction of the step ...
    assert np.abs(fast.runs[0].y - continuous.runs[0].y).max() < 0.02 * s.simulation.nonlinear_step
    # ... and not pole placement's affine law
    assert np.abs(fast.runs[0].y - affine.runs[0].y).max() > 1e-4


def test_a_controller_with_a_state_of_its_own_is_not_sampled(nominal):
    s, model = nominal
    sf = ad.design_state_feedback_of(model, ad.spec_for("integral", s))
    with pytest.raises(ad.ModelError, match=r"^implementation: the kind 'integral' has a continuous state"):
        ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=s.arm,
                                 implementation=Implementation(sample_period_s=0.01))


def _kinds_and_forms():
    return [(k, f) for k in ad.controller_kinds() for f in ("estimator", "compensator")]


@pytest.mark.parametrize(("kind", "form"), _kinds_and_forms())
def test_every_kind_in_every_observer_form_runs_as_itself_or_is_refused(nominal, kind, form):
    s, model = nominal
    spec = ad.spec_for(kind, s)
    comp = ad.design_controller(model, dataclasses.replace(s.design, controller=spec), noise=s.noise)
    k = ad.controller_kind(kind)
    build = dict(plant="nonlinear", arm=s.arm, L=comp.L, observer_form=form)
    if not k.accepts_estimate:
        with pytest.raises(ad.ModelError, match=r"^observer: the kind 'computed_torque' cancels"):
            ad.MakeClosedLoopDiagram(model, comp.sf, **build)
        return
    cd = ad.MakeClosedLoopDiagram(model, comp.sf, **build)
    res = ad.simulate_steps(cd, s)
    pp = ad.design_controller(model, s.design, noise=s.noise)
    ref = ad.simulate_steps(ad.MakeClosedLoopDiagram(model, pp.sf, **{**build, "L": pp.L}), s)
    differs = np.abs(res.runs[0].y - ref.runs[0].y).max()
    if kind == "pole_placement":
        assert differs == 0.0
    else:  # its own law: not pole placement's numbers under another label
        assert differs > 1e-6


def test_the_implementation_section_is_refused_in_one_line_where_a_command_does_not_apply_it():
    s = ad.load_scenario(text="implementation: {sample_period_s: 0.01}")
    for command, why in (("compare", "draws the report's continuous Fig5"),
                         ("robustness", "sweeps the continuous loop"),
                         ("experiment margins", "takes the margins of the continuous loop"),
                         ("experiment digital", "sweeps its own sample rates"),
                         ("experiment disturbance", "runs every design's continuous controller")):
        with pytest.raises(ad.ConfigError, match=rf"^implementation: {command} {why}.*sample_period_s: null"):
            ad.check_sections(s, command)
    with pytest.raises(ad.ConfigError, match=r"^implementation: experiment margins"):
        ad.run_experiment("margins", s)
    with pytest.raises(ad.ConfigError, match=r"^implementation: robustness"):
        ad.make_job(s)
    with pytest.raises(ad.ConfigError, match=r"^implementation: a sampled controller .* expected --diagram sf"):
        ad.build_for(s, "obc", "nonlinear")
    ad.check_sections(s, "simulate")
    ad.check_sections(s, "animate")


def test_the_cli_simulate_runs_the_sampled_loop_and_reports_its_divergence(capsys):
    from arm_drake.cli import main

    assert main(["simulate", "--plant", "nonlinear", "--set", "implementation: {sample_period_s: 0.25}"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "diverged" in err and "sampled_state_feedback_nonlinear" in err
    assert main(["simulate", "--plant", "nonlinear", "--json", "--set", SAMPLED_20HZ]) == 0
    out = capsys.readouterr().out
    assert '"diagram": "sampled_state_feedback_nonlinear"' in out


@dataclasses.dataclass
class Renamed:
    def validate(self, path):
        pass


@dataclasses.dataclass
class Lqr:  # the built-in tag, from another module
    def validate(self, path):
        pass


def _design(model, spec):
    return ad.controller_kind("lqr").design(model, ad.Lqr())


@pytest.mark.parametrize(("name", "schema", "message"), [
    ("lqr", Renamed, r"the name 'lqr' is a built-in kind's"),
    ("my_lqr", Lqr, r"the tag !Lqr is a built-in kind's"),
    ("my-lqr", Renamed, r"expected a Python identifier"),
    ("", Renamed, r"expected a Python identifier"),
])
def test_registering_over_a_built_in_or_a_bad_name_is_refused(name, schema, message):
    with pytest.raises(ad.ConfigError, match=rf"^kind\.name: .*{message}"):
        ad.register_controller_kind(ad.ControllerKind(name=name, schema=schema, design=_design))
    assert ad.controller_kind("lqr").schema is ad.Lqr
    assert ad.load_scenario(scenario_name="Lqr").design.controller.__class__ is ad.Lqr


def test_a_registered_name_is_not_silently_replaced_and_a_built_in_is_not_removed():
    ad.register_controller_kind(ad.ControllerKind(name="renamed", schema=Renamed, design=_design))
    try:
        with pytest.raises(ad.ConfigError, match=r"^kind\.name: 'renamed' is registered already"):
            ad.register_controller_kind(ad.ControllerKind(name="renamed", schema=Renamed, design=_design))
    finally:
        ad.unregister_controller_kind("renamed")
    with pytest.raises(ad.ConfigError, match=r"^kind: 'pole_placement' is built in"):
        ad.unregister_controller_kind("pole_placement")
