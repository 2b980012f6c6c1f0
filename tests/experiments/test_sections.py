"""Sections are applied and refused by declaration: an experiment or command refuses every loop section it does
not declare, with no table to edit."""

import pytest

import arm_drake as ad
from arm_drake.errors import ConfigError
from arm_drake.experiments.sections import COMMAND_SECTIONS, LOOP_SECTIONS, check_sections
from arm_drake.experiments.registry import experiment, unregister_experiment

DRIVETRAIN = "arm: {drivetrain: {coulomb_friction_Nm: [0.1, 0.1, 0.1]}}"
SAMPLED = "implementation: {sample_period_s: 0.01}"


@pytest.fixture
def registered():
    names = []

    def register(**kw):
        exp = ad.register_experiment(ad.Experiment(run=lambda ctx: None, parts=("steps",), summary="a test's", **kw))
        names.append(exp.name)
        return exp

    yield register
    for n in names:
        unregister_experiment(n)


def test_an_experiment_that_declares_nothing_refuses_the_drivetrain_and_the_sampled_controller(registered):
    registered(name="declares-nothing")
    with pytest.raises(ConfigError, match=r"^arm\.drivetrain: experiment declares-nothing does not apply it; "
                                          r"expected the drivetrain off"):
        ad.run_experiment("declares-nothing", ad.load_scenario(text=DRIVETRAIN))
    with pytest.raises(ConfigError, match=r"^implementation: experiment declares-nothing does not run a sampled "
                                          r"controller; expected implementation\.sample_period_s: null \(the "
                                          r"sampled controller runs in simulate, animate and experiment digital\)"):
        ad.run_experiment("declares-nothing", ad.load_scenario(text=SAMPLED))


def test_an_experiment_that_declares_the_drivetrain_takes_it_and_says_why_it_refuses_the_rest(registered):
    registered(name="declares-drivetrain", sections=("arm.drivetrain",),
               refuses={"implementation": "runs its own continuous loop"})
    check_sections(ad.load_scenario(text=DRIVETRAIN), "experiment declares-drivetrain", "nonlinear")
    # the drivetrain acts on the nonlinear arm only
    with pytest.raises(ConfigError, match=r"^arm\.drivetrain: experiment declares-drivetrain runs the linear "
                                          r"plant, the rigid design model; expected the drivetrain off"):
        check_sections(ad.load_scenario(text=DRIVETRAIN), "experiment declares-drivetrain", "linear")
    with pytest.raises(ConfigError, match=r"^implementation: experiment declares-drivetrain runs its own "
                                          r"continuous loop; expected"):
        check_sections(ad.load_scenario(text=SAMPLED), "experiment declares-drivetrain")


def test_a_command_of_no_declaration_refuses_every_loop_section():
    for text, section in ((DRIVETRAIN, "arm.drivetrain"), (SAMPLED, "implementation")):
        with pytest.raises(ConfigError, match=rf"^{section}: new-command "):
            check_sections(ad.load_scenario(text=text), "new-command")
    # and nothing is refused where nothing is set
    check_sections(ad.default_scenario(), "new-command")


def test_the_declarations_name_only_loop_sections():
    declared = [(c, s) for c, d in COMMAND_SECTIONS.items() for s in (*d.applies, *d.refuses)]
    declared += [(n, s) for n in ad.experiment_names() for s in (*experiment(n).sections, *experiment(n).refuses)]
    assert {s for _, s in declared} <= set(LOOP_SECTIONS), declared
