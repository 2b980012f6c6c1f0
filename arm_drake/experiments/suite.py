"""The named experiments beyond the report: each design beside the report's pole placement.

Every experiment returns one JSON-ready object (the ``--json`` contract):
``experiment``, ``plant``, ``model`` (the linearization the designs used: A, B,
C, x0, u0) and ``designs``, each with ``name``, ``kind``, its gains (``K``,
``G``; ``Ki``, ``L``, ``Q``, ``R``, ``W``, ``V`` where they exist),
``closed_loop_poles`` and the experiment's entries:

* ``pairs`` and ``meets_spec``: the three reference steps (9 pairs);
* ``disturbance``: the scenario's joint-torque disturbance (see :mod:`.disturbance`);
* ``noise``: seeded measurement and torque noise, the design's K acting on an
  observer's estimate (see :mod:`.noise`);
* ``limits``: the steps again with the joint torques limited (the scenario's
  ``arm.effort_limits``, or the sizing rule of :mod:`arm_drake.model.ratings`),
  with ``spec_met_within_limits``.

The experiment functions also return the recorded runs, for the figures.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np

from ..config import Kalman, Luenberger
from ..config.remedies import DisturbanceObserver
from ..config.schema import Scenario, check_sweep_samples
from ..design.controller import closed_loop_poles, luenberger_factor, observer_gain
from ..design.placement import StateFeedbackDesign
from ..errors import ConfigError, SimulationError, one_line
from ..model.linearize import LinearModel, linear_model
from ..model.plant import MakeArmPlant, dynamics_terms
from ..model.ratings import SIZING_FACTOR, sized_effort_limits
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.kinds import (
    controller_kind,
    controller_kinds,
    design_state_feedback_of,
    kind_entries,
    spec_for,
)
from .digital import run_digital
from .disturbance import disturbance_entry, model_entry
from .margins import frequency_grid, margins_entry, observer_cost
from .metrics import count_meeting_spec
from .noise import MakeNoisyLoop, run_noise
from .parallel import InlineExecutor, map_units
from .progress import progress_bar
from .registry import PartRun, experiment, part, part_names
from .sections import check_sections, loop_sections
from .simulate import simulate_steps
from .tracking import run_tracking_experiment, run_tracking_samples
from .workspace import make_workspace_job, run_workspace, workspace_offsets


@dataclass(kw_only=True)
class Case:
    """One design of an experiment.

    Attributes
    ----------
    name : str
        Unique in the experiment (``integral_no_anti_windup``, ``pole_placement+kalman``).
    kind : str
        The registered controller kind (``pole_placement``, ``lqr``, ...).
    spec : object
        The kind's configuration the design was made from.
    sf : StateFeedbackDesign
    L : ndarray or None
        The observer gain where the experiment has an observer.
    gains : dict
        What the kind and the observer add to the JSON (``Q``, ``R``, ``riccati_residual``, ``Ki``, ``W``, ``V``).
    disturbance_observer : DisturbanceObserver or None
        The loop's observer when it is a disturbance observer (``L`` then None).
    """

    name: str
    kind: str
    spec: object  # any registered kind's schema (PolePlacement, Lqr, a plugin's): no common base class
    sf: StateFeedbackDesign
    L: np.ndarray | None = None
    gains: dict = field(default_factory=dict)
    disturbance_observer: object = None


def state_feedback_case(model, scenario: Scenario, kind: str, *, spec=None, name: str | None = None) -> Case:
    """The state feedback of ``kind`` on ``model``, from ``spec`` or else the kind's configuration
    beside the scenario's (:func:`~arm_drake.systems.kinds.spec_for`: the scenario's own controller if
    of that kind, else the kind's defaults with the scenario's pole pattern).

    Raises
    ------
    ConfigError
        For a kind that is not registered.
    DesignError
        When the design cannot be done (the message starts with the kind).
    """
    spec = spec if spec is not None else spec_for(kind, scenario)
    sf = design_state_feedback_of(model, spec, name_errors=True)
    return Case(name=name or kind, kind=kind, spec=spec, sf=sf, gains=kind_entries(model, spec, sf))


def with_observer(model, case: Case, observer: str, scenario: Scenario) -> Case | None:
    """``case`` with a Luenberger observer (the controller's poles on x times the scenario's factor, or the
    report's 5) or the Kalman filter of the scenario's noise; named ``<case>+<observer>``. None for a kind that
    does not accept an estimate (:attr:`~arm_drake.ControllerKind.accepts_estimate`: computed torque)."""
    if not controller_kind(case.kind).accepts_estimate:
        return None
    specs = {"luenberger": Luenberger(factor=luenberger_factor(scenario.design)), "kalman": Kalman()}
    if observer not in specs:  # a caller's bug, not a user's input
        raise ValueError(f"observer: expected one of {', '.join(specs)}, got {observer!r}")
    obs = observer_gain(model, specs[observer], case.sf, noise=scenario.noise)
    return Case(name=f"{case.name}+{observer}", kind=case.kind, spec=case.spec, sf=case.sf, L=obs.L,
                gains={**case.gains, **obs.entries})


def with_disturbance_observer(case: Case, scenario: Scenario) -> Case | None:
    """``case`` with the scenario's disturbance observer (``design.disturbance_observer``, else its defaults),
    named ``<case>+disturbance_observer``; None for a kind that does not accept an estimate."""
    if not controller_kind(case.kind).accepts_estimate:
        return None
    dob = scenario.design.disturbance_observer or DisturbanceObserver()
    return Case(name=f"{case.name}+disturbance_observer", kind=case.kind, spec=case.spec, sf=case.sf,
                gains={**case.gains, "disturbance_observer": dataclasses.asdict(dob)}, disturbance_observer=dob)


def design_entry(case: Case, model) -> dict:
    """The JSON of one design: name, kind, gains (the kind's own among them) and closed-loop poles
    (controller, then observer)."""
    sf = case.sf
    poles = closed_loop_poles(model, sf, case.L)
    out = {"name": case.name, "kind": case.kind, "K": sf.K, "G": sf.G, "placement": sf.placement,
           "closed_loop_poles": [[float(p.real), float(p.imag)] for p in poles]}
    if case.L is not None:
        out["L"] = case.L
    out.update(case.gains)
    return out


def steps_entry(case: Case, model, scenario: Scenario, plant_kind: str, *, torque_limits=None):
    """The three steps of ``case``'s state feedback: (``pairs``/``meets_spec``/``off_diagonal_peak``, runs).

    Without ``torque_limits``: the unlimited reference run (the limits act only as the loop's Saturation).
    """
    cd = MakeClosedLoopDiagram(model, case.sf, plant=plant_kind, arm=scenario.arm, torque_limits=torque_limits)
    steps = simulate_steps(cd, scenario)
    pay = steps.payload()
    off = [p["peak"] for p in pay["pairs"] if p["input"] != p["output"]]
    return {**pay, "meets_spec": count_meeting_spec(pay["pairs"], scenario.search), "off_diagonal_peak": max(off)}, steps.runs


#: The integral experiment's default limits: this many times the holding torque at the operating point.
ANTI_WINDUP_DEMO_FACTOR = 1.2


def experiment_limits(scenario: Scenario, *, model=None, demonstrate_windup: bool = False) -> tuple[list, str]:
    """The torque limits [N m] of the limited runs, and where they come from.

    ``arm.effort_limits`` where set. Otherwise the sizing rule of
    :mod:`arm_drake.model.ratings` (twice the worst-case static holding torque),
    or, with ``demonstrate_windup`` (the integral experiment), limits just
    above what holds the arm at its operating point
    (:data:`ANTI_WINDUP_DEMO_FACTOR` x g(q0), from ``model.u0``): the sizing
    rule's limits are never reached by the 0.05 rad steps, so the integrator
    would never wind up and anti-windup would show nothing.
    """
    if scenario.arm.effort_limits is not None:
        return list(scenario.arm.effort_limits), "arm.effort_limits"
    if demonstrate_windup:
        values = [float(f"{v:.6g}") for v in ANTI_WINDUP_DEMO_FACTOR * np.abs(np.asarray(model.u0, dtype=float))]
        return values, (f"{ANTI_WINDUP_DEMO_FACTOR:g} x the holding torque at the operating point (the integral "
                        "experiment's default: tight enough that the steps saturate and the integrator winds up; "
                        "arm.effort_limits overrides)")
    sized = sized_effort_limits(scenario.arm)
    if min(sized) <= 0:
        raise ConfigError(f"arm.gravity: the sizing rule sizes the motors for holding the arm against gravity, "
                          f"which is {scenario.arm.gravity:g} m/s^2 here, so it gives limits {sized} N m; expected "
                          "arm.effort_limits for a limited run")
    return sized, (f"sizing rule: {SIZING_FACTOR:g} x the worst-case static holding torque "
                   "(arm_drake.model.ratings; the report gives no motor rating)")


def holding_torques_at_targets(model, scenario: Scenario) -> np.ndarray:
    """g(q) [N m] at each step's target q0 + step e_i (rows: steps 1..3, columns: joints), from Drake's plant.

    The torque the motors must give to hold the arm still where the step sends it.
    """
    plant = MakeArmPlant(scenario.arm)
    context = plant.CreateDefaultContext()
    q0 = np.asarray(model.q0, dtype=float)
    amp = scenario.simulation.nonlinear_step
    return np.array([dynamics_terms(plant, context, q0 + amp * np.eye(3)[i], np.zeros(3))[2] for i in range(3)])


def limits_entry(case: Case, model, scenario: Scenario, *, limits, unlimited: dict, holding=None):
    """The steps with the torques limited: the ``limits`` object and the runs.

    ``spec_met_within_limits``: all 9 pairs meet the spec with the torque
    limited; ``statically_infeasible_steps``: the steps whose target needs more
    holding torque (g at the target, ``holding_torque_at_target_Nm``) than a
    limit allows, which no design can settle at;
    ``spec_met_only_by_exceeding_limits``: the pairs meet the spec without the
    limits, whose run asks for more torque than a limit allows, and not with
    them, while every target can be held (a transient shortfall, not a static one).
    """
    limited, runs = steps_entry(case, model, scenario, "nonlinear", torque_limits=limits)
    lim = limited["limits"]
    lim_arr = np.asarray(limits)
    # g at the targets is the same for every design: run_cases computes it once
    holding = holding_torques_at_targets(model, scenario) if holding is None else np.asarray(holding)
    infeasible = [i + 1 for i in range(holding.shape[0]) if np.any(np.abs(holding[i]) > lim_arr)]
    # the unlimited run's largest absolute torque per joint
    needed = [max(abs(float(v)) for v in col) for col in zip(*unlimited["peak_command_Nm"])]
    exceeds = bool(np.any(np.asarray(needed) > lim_arr))
    met_limited, met_free = limited["meets_spec"] == 9, unlimited["meets_spec"] == 9
    lim.update({"pairs": limited["pairs"], "meets_spec": limited["meets_spec"],
                "meets_spec_unlimited": unlimited["meets_spec"], "peak_unlimited_Nm": needed,
                "unlimited_exceeds_limits": exceeds, "spec_met_within_limits": met_limited,
                "holding_torque_at_target_Nm": holding.tolist(), "statically_infeasible_steps": infeasible,
                "spec_met_only_by_exceeding_limits": bool(met_free and exceeds and not met_limited and not infeasible)})
    return lim, runs


def _peak_command(runs) -> list:
    """Per input run, the largest absolute commanded torque per joint [N m]."""
    return [np.max(np.abs(r.u), axis=1).tolist() for r in runs]


def noise_entry(case: Case, model, scenario: Scenario, plant_kind: str):
    """``case`` (with an observer) under the scenario's noise: (``noise`` object, NoiseRun)."""
    cd = MakeNoisyLoop(model, case.sf, case.L, plant=plant_kind, arm=scenario.arm, noise=scenario.noise,
                       torque_limits=loop_sections(scenario, plant_kind)["torque_limits"])
    run = run_noise(cd, scenario.noise, scenario.simulation.t_final, scenario.noise.simulator)
    nz = scenario.noise
    return {**run.metrics(), "measurement_intensity": list(nz.measurement_intensity),
            "process_intensity": list(nz.process_intensity), "sample_period_s": nz.sample_period_s}, run


@dataclass
class ExperimentResult:
    """An experiment's JSON object and its recorded runs (name -> {"steps", "limited", "noise", "disturbance"})."""

    payload: dict
    runs: dict


def _model_for(scenario: Scenario, plant_kind: str):
    return linear_model(scenario, "drake", "equilibrium" if plant_kind == "nonlinear" else "report")


def payload_head(name: str, plant_kind: str, model, scenario: Scenario=None) -> dict:
    """The keys every experiment's JSON starts with (``spec`` where ``scenario`` is given: step metrics)."""
    head = {"experiment": name, "plant": plant_kind, "model": model_entry(model)}
    if scenario is not None:
        head["spec"] = {"max_overshoot_pct": scenario.search.max_overshoot_pct,
                        "max_settling_time_s": scenario.search.max_settling_time_s}
    return head


def run_cases(name: str, scenario: Scenario, plant_kind: str, model, *, cases, parts: dict, executor=None,
              progress: bool = False) -> ExperimentResult:
    """Run ``cases`` (designed on ``model``) through ``parts``; the experiment's result.

    ``parts`` maps registered parts that have a per-design run (:class:`~arm_drake.experiments.registry.PartRun`:
    ``steps``, ``limits``, ``disturbance``, ``noise``, ``margins`` or a plugin's) to their option (``True``, or
    the limits' ``"windup"``: the integral experiment's limits, see :func:`experiment_limits`); they run in
    registration order. The designs go over ``executor`` (inline by default), one design per unit, with the
    inline run's results; ``progress``: a bar counting the designs (on a terminal).

    Raises
    ------
    ConfigError
        For a part that is not registered or has no per-design run.
    """
    designs, runs = [], {}
    chosen = {n: part(n) for n in part_names() if parts.get(n)}
    for n in parts:
        if part(n).runner() is None:  # an unknown name is refused by part() itself
            raise ConfigError(f"parts: {n!r} has no per-design run; expected one of "
                              f"{', '.join(m for m in part_names() if part(m).runner() is not None)}")
    prepared = {}
    for n, p in chosen.items():
        prepare = p.runner().prepare
        prepared[n] = prepare(scenario, plant_kind, model, parts[n]) if prepare is not None else None
    job = CasesJob(scenario=scenario, plant_kind=plant_kind, model=model, cases=tuple(cases), parts=tuple(chosen),
                   prepared=prepared)
    bar = progress_bar(len(cases), name, "design", progress)
    units = [[i] for i in range(len(cases))]
    for unit, done in zip(units, map_units(executor or InlineExecutor(), evaluate_cases, job, units,
                                           kept="nothing of the experiment is kept; run it again")):
        for i, (entry, rec) in zip(unit, done):
            designs.append(entry)
            runs[cases[i].name] = rec
        bar.update(len(done))
    bar.close()
    payload = {**payload_head(name, plant_kind, model, scenario), "designs": designs}
    for n, p in chosen.items():
        finish = p.runner().finish
        if finish is not None:
            payload.update(finish(payload, job))
    return ExperimentResult(payload, runs)


@dataclass(frozen=True, kw_only=True)
class CasesJob:
    """What every design of :func:`run_cases` needs, picklable (the scenario is plain dataclasses).

    ``parts``: the parts to run, in order; ``prepared``: what each part's ``prepare`` computed once for all
    designs (its torque limits, say)."""

    scenario: Scenario
    plant_kind: str
    model: LinearModel
    cases: tuple
    parts: tuple
    prepared: dict


def evaluate_cases(job: CasesJob, indices) -> list[tuple[dict, dict]]:
    """(JSON entry, recorded runs) of the designs ``indices``: a design whose simulation fails or diverges is
    that design's result (``status: failed`` and the ``reason``), and the others still run. A pure function of
    its arguments."""
    out = []
    for i in indices:
        case = job.cases[i]
        entry, rec, scratch = design_entry(case, job.model), {}, {}
        try:
            for n in job.parts:  # in registration order: the steps' unlimited run before the limited one
                part(n).runner().evaluate(entry, rec, case, job, scratch)
            entry["status"] = "ok"
        except SimulationError as exc:  # one design's failure is that design's result; the others still run
            entry = {**design_entry(case, job.model), "status": "failed", "reason": one_line(exc)}
            rec = {}
        out.append((entry, rec))
    return out


def _unlimited_steps(rec, case, job, scratch) -> dict:
    """The design's three steps without torque limits (made once, for the steps and the limits parts)."""
    if "unlimited" not in scratch:
        st, rec["steps"] = steps_entry(case, job.model, job.scenario, job.plant_kind)
        st["peak_command_Nm"] = _peak_command(rec["steps"])
        scratch["unlimited"] = st
    return scratch["unlimited"]


def _evaluate_steps(entry, rec, case, job, scratch) -> None:
    st = _unlimited_steps(rec, case, job, scratch)
    entry.update({k: st[k] for k in ("pairs", "meets_spec", "off_diagonal_peak", "peak_command_Nm")})


def _finish_steps(payload, job) -> dict:
    # an experiment that declares arm.effort_limits applies them in its limited runs; its steps are the
    # unlimited reference those compare with, and say so
    if job.scenario.arm.effort_limits is None:
        return {}
    return {"steps_torque_limits": "none: the steps are the unlimited reference of the limited runs "
                                   "(arm.effort_limits act in the limits part)"}


def _prepare_limits(scenario: Scenario, plant_kind, model, option) -> dict:
    if plant_kind != "nonlinear":
        return {"values": None, "holding": None,
                "source": "none: torque limits act on the absolute torque of the nonlinear arm (--plant nonlinear)"}
    values, source = experiment_limits(scenario, model=model, demonstrate_windup=option == "windup")
    # g at the targets is the same for every design: computed once
    return {"values": values, "holding": holding_torques_at_targets(model, scenario), "source": source}


def _evaluate_limits(entry, rec, case, job, scratch) -> None:
    lim = job.prepared["limits"]
    if lim["values"] is not None:
        entry["limits"], rec["limited"] = limits_entry(case, job.model, job.scenario, limits=lim["values"],
                                                       unlimited=_unlimited_steps(rec, case, job, scratch),
                                                       holding=lim["holding"])


def _evaluate_disturbance(entry, rec, case, job, scratch) -> None:
    entry["disturbance"], rec["disturbance"] = disturbance_entry(job.model, case.sf, job.scenario, job.plant_kind)


def _evaluate_noise(entry, rec, case, job, scratch) -> None:
    entry["noise"], rec["noise"] = noise_entry(case, job.model, job.scenario, job.plant_kind)


def _finish_noise(payload, job) -> dict:
    nz = job.scenario.noise
    return {"noise": {"seed": nz.seed, "sample_period_s": nz.sample_period_s}}


def _evaluate_margins(entry, rec, case, job, scratch) -> None:
    entry["loop"] = ("disturbance_observer" if case.disturbance_observer is not None
                     else "observer_based" if case.L is not None else "state_feedback")
    entry["margins"], rec["sigma"] = margins_entry(job.model, case, plant=job.plant_kind, arm=job.scenario.arm,
                                                   disturbance_observer=case.disturbance_observer)


def _finish_margins(payload, job) -> dict:
    return {"frequency_grid_rad_s": frequency_grid(),
            "observer_cost_at_input": observer_cost([d for d in payload["designs"] if d["status"] == "ok"])}


#: The per-design runs of the built-in parts (``experiments/registry.py`` names them).
STEPS = PartRun(evaluate=_evaluate_steps, finish=_finish_steps)
LIMITS = PartRun(evaluate=_evaluate_limits, prepare=_prepare_limits,
                 finish=lambda payload, job: {"limits_source": job.prepared["limits"]["source"]})
DISTURBANCE = PartRun(evaluate=_evaluate_disturbance)
NOISE = PartRun(evaluate=_evaluate_noise, finish=_finish_noise)
MARGINS = PartRun(evaluate=_evaluate_margins, finish=_finish_margins)


def _workspace(scenario: Scenario, only, executor, progress: bool = False) -> ExperimentResult:
    """The workspace map (:mod:`.workspace`) over ``executor``: its designs' entries and fractions, its cells."""
    if only is not None:
        scenario = dataclasses.replace(scenario, workspace=dataclasses.replace(scenario.workspace, designs=[
            k for k in scenario.workspace.designs if k in only]))
    job = make_workspace_job(scenario)
    parts = run_workspace(job, executor=executor or InlineExecutor(), block=scenario.workspace.block,
                          progress=progress)
    fractions = {d["name"]: d for d in parts.pop("workspace_designs")}
    model = job.model
    designs = [{**design_entry(Case(name=n, kind=sf.kind, spec=None, sf=sf), model),
                "fraction_meeting_spec": fractions[n]["fraction_meeting_spec"],
                **{key: fractions[n][key] for key in ("diverged_cells", "peak_command_Nm", "peak_applied_Nm",
                                                      "effort_limits_Nm")}} for n, sf in job.designs]
    d1, d2 = workspace_offsets(scenario)
    ws = scenario.workspace
    head = payload_head("workspace", "nonlinear", model, scenario)
    head["spec"]["max_final_error_pct"] = ws.max_final_error_pct
    payload = {**head, "workspace": {"q1_offsets_rad": d1, "q2_offsets_rad": d2,
                                     "q3_rad": float(model.q0[2]), "cells": list(ws.cells),
                                     "t_final_s": ws.simulation.t_final},
               "designs": designs, "cells": parts["cells"]}
    return ExperimentResult(payload, {})


def run_experiment(name: str, scenario: Scenario, plant_kind: str = "nonlinear", only=None, *, executor=None,
                   samples: int | None = None, progress: bool = False) -> ExperimentResult:
    """Run the registered experiment ``name`` (:func:`~arm_drake.experiments.registry.experiment_names`) on
    ``scenario``.

    Parameters
    ----------
    name : str
    scenario : Scenario
    plant_kind : {"nonlinear", "linear"}
        The plant the designs run on (designed at the gravity-compensated
        equilibrium for the nonlinear arm, at the scenario's point for the linear one).
    only : sequence of str, optional
        Keep only the designs of these names (all by default).
    executor : Executor, optional
        Where the independent work runs (a process pool, a Dask client's executor): the designs of the
        experiments that go through :func:`run_cases`, the digital sweep's runs, the ``workspace`` map's cells,
        the tracking samples; inline by default. The results are the inline run's.
    samples : int, optional
        ``tracking`` only: also run every design on this many arms of ``robustness.uncertainty``
        (``robustness.seed``), the designs made on the nominal arm.
    progress : bool
        A bar on stderr counting the experiment's designs, runs or cells (shown on a terminal only).

    Raises
    ------
    ConfigError
        For an unknown name.
    ArmDrakeError
        When a design or a simulation cannot be done.

    Examples
    --------
    >>> import arm_drake as ad
    >>> result = ad.run_experiment("decoupling", ad.default_scenario())
    >>> [(d["name"], d["meets_spec"]) for d in result.payload["designs"]]
    [('pole_placement', 9), ('decoupling', 9)]
    """
    exp = experiment(name)
    check_sections(scenario, f"experiment {name}", plant_kind)
    if samples is not None:
        if not exp.samples:
            raise ConfigError(f"samples: the tracking experiment's (its runs on perturbed arms); the {name} "
                              "experiment has none")
        if plant_kind != "nonlinear":
            raise ConfigError("samples: perturbed arms are nonlinear plants; expected --plant nonlinear")
        check_sweep_samples(samples, "samples")
    if exp.nonlinear_only is not None and plant_kind != "nonlinear":
        raise ConfigError(f"--plant: {exp.nonlinear_only}; expected --plant nonlinear")
    context = ExperimentContext(name=name, scenario=scenario, plant_kind=plant_kind, only=only, executor=executor,
                                samples=samples, progress=progress)
    result = exp.runner()(context)
    result.payload.setdefault("parts", list(exp.parts))  # tracking says which of its parts it ran
    return result


@dataclass(kw_only=True)
class ExperimentContext:
    """What an experiment's run function gets (:func:`run_experiment` builds it after the common checks)."""

    name: str
    scenario: Scenario
    plant_kind: str
    only: Sequence[str] | None = None
    executor: Executor | None = None
    samples: int | None = None
    progress: bool = False
    _model: LinearModel | None = None

    @property
    def model(self):
        """The design model: at the gravity-compensated equilibrium on the nonlinear arm, the scenario's point
        on the linear one (made once)."""
        if self._model is None:
            self._model = _model_for(self.scenario, self.plant_kind)
        return self._model

    def sf(self, kind: str, **kw) -> Case:
        """The state-feedback case of ``kind`` (:func:`state_feedback_case`)."""
        return state_feedback_case(self.model, self.scenario, kind, **kw)

    def observed(self, case: Case, observer: str) -> Case | None:
        """``case`` with an observer (:func:`with_observer`), None where its kind takes no estimate."""
        return with_observer(self.model, case, observer, self.scenario)

    def every(self) -> list:
        """The state-feedback case of every registered kind: a registered kind runs wherever every design does."""
        return [self.sf(k) for k in controller_kinds()]

    def no_anti_windup(self) -> Case:
        """Integral action without its anti-windup (the windup demonstration)."""
        spec = spec_for("integral", self.scenario)
        return self.sf("integral", spec=dataclasses.replace(spec, anti_windup=False), name="integral_no_anti_windup")

    def run(self, cases, **parts) -> ExperimentResult:
        """:func:`run_cases` on the cases ``only`` keeps."""
        kept = [c for c in cases if c is not None and (self.only is None or c.name in self.only)]
        return run_cases(self.name, self.scenario, self.plant_kind, self.model, cases=kept, parts=parts,
                         executor=self.executor, progress=self.progress)


def run_disturbance(ctx: ExperimentContext) -> ExperimentResult:
    """Every design under the scenario's disturbance."""
    return ctx.run(ctx.every(), disturbance=True)


def run_integral(ctx: ExperimentContext) -> ExperimentResult:
    """Integral action beside pole placement, with and without anti-windup, its windup under limits."""
    return ctx.run([ctx.sf("pole_placement"), ctx.sf("integral"), ctx.no_anti_windup()], steps=True,
                   disturbance=True, limits="windup")


def run_lqr(ctx: ExperimentContext) -> ExperimentResult:
    """LQR beside pole placement."""
    return ctx.run([ctx.sf("pole_placement"), ctx.sf("lqr")], steps=True)


def run_decoupling(ctx: ExperimentContext) -> ExperimentResult:
    """Decoupling beside pole placement."""
    return ctx.run([ctx.sf("pole_placement"), ctx.sf("decoupling")], steps=True)


def run_torque_limits(ctx: ExperimentContext) -> ExperimentResult:
    """Every design with torque limits, and integral action without anti-windup."""
    return ctx.run(ctx.every() + [ctx.no_anti_windup()], limits=True)


def run_kalman(ctx: ExperimentContext) -> ExperimentResult:
    """The report's observer and the Kalman filter under noise."""
    pp, lq = ctx.sf("pole_placement"), ctx.sf("lqr")
    return ctx.run([ctx.observed(pp, "luenberger"), ctx.observed(pp, "kalman"), ctx.observed(lq, "kalman")],
                   noise=True)


def run_margins(ctx: ExperimentContext) -> ExperimentResult:
    """Every design alone and with each observer, the disturbance observer among them (where its kind takes an
    estimate)."""
    return ctx.run([c for case in ctx.every() for c in (case, ctx.observed(case, "luenberger"),
                                                       ctx.observed(case, "kalman"),
                                                       with_disturbance_observer(case, ctx.scenario))],
                   margins=True)


def run_compare_designs(ctx: ExperimentContext) -> ExperimentResult:
    """Every design through the steps, the disturbance and the limits on the measured state, and through the
    noise with the Kalman filter (one observer for all: a design's name is its kind); a kind that takes no
    estimate (computed torque) runs the noise on its measured state."""
    cases = [ctx.observed(case, "kalman") or case for case in ctx.every()]
    for c in cases:
        c.name = c.kind
    return ctx.run(cases, steps=True, disturbance=True, noise=True, limits=True)


def run_digital_experiment(ctx: ExperimentContext) -> ExperimentResult:
    """``digital.designs`` as sampled controllers over the rates and velocity sources."""
    cases = [ctx.sf(k) for k in ctx.scenario.digital.designs]
    parts, runs = run_digital(ctx.scenario, ctx.plant_kind, ctx.model, cases=cases, executor=ctx.executor,
                              progress=ctx.progress)
    payload = {**payload_head(ctx.name, ctx.plant_kind, ctx.model, ctx.scenario),
               "designs": [design_entry(c, ctx.model) for c in cases], **parts}
    return ExperimentResult(payload, runs)


def run_tracking(ctx: ExperimentContext) -> ExperimentResult:
    """``trajectory.designs`` along the motion, and on perturbed arms with ``samples``."""
    model, scenario = ctx.model, ctx.scenario
    cases = [c for c in (ctx.sf(k) for k in scenario.trajectory.designs) if ctx.only is None or c.name in ctx.only]
    parts, runs = run_tracking_experiment(scenario, ctx.plant_kind, model, cases=cases, progress=ctx.progress)
    tracked = {d["name"]: d["tracking"] for d in parts.pop("tracking_designs")}
    designs = [{**design_entry(c, model), "tracking": tracked[c.name]} for c in cases]
    shown = ["tracking"]
    if ctx.samples is not None:
        parts["samples"] = run_tracking_samples(scenario, model, cases, samples=ctx.samples,
                                                executor=ctx.executor or InlineExecutor(), progress=ctx.progress)
        for d in designs:
            d["tracking_samples"] = parts["samples"]["designs"][d["name"]]
        shown.append("tracking_samples")
    return ExperimentResult({**payload_head(ctx.name, ctx.plant_kind, model), **parts, "designs": designs,
                             "parts": shown}, runs)


def run_workspace_map(ctx: ExperimentContext) -> ExperimentResult:
    """The workspace map over the executor."""
    return _workspace(ctx.scenario, ctx.only, ctx.executor, ctx.progress)
