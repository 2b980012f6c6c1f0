"""The drivetrain experiment: every design on the arm with gearbox friction, backlash, elastic joints and
motor limits, one effect at a time, then all together, and a sweep of each effect's value (for the
``sweep_designs``: the report's pole placement and integral action by default).

The designs are made on the nominal rigid model at the gravity-compensated equilibrium (what a user who
takes the report's design to hardware has); each runs the three reference steps on the nonlinear arm with
the case's ``arm.drivetrain`` (:mod:`arm_drake.systems.drivetrain`).  Per design and case:

- ``pairs_meeting_spec``: the 9 pairs within the spec's overshoot and settling time that also end within
  ``drivetrain_experiment.max_final_error_pct`` of their target (friction can stop a joint short and still
  "settle" in the 2 % band about where it stopped);
- ``max_final_error_rad`` (at the end of the horizon), ``max_settling_time_s`` (null: a pair did not settle);
- ``limit_cycle``: an oscillation of at least ``limit_cycle_amplitude_rad`` that persists over the run's
  last quarter (:func:`limit_cycle`), with its amplitude [rad], period [s] and growth (its swing over the
  quarter's second half against the first: near 1 a limit cycle, well above 1 a loop going unstable);
- with motors modelled, the peak current [A] and voltage [V] per joint.

Each sweep varies one effect's value, in the order of growing severity (Coulomb level and play up,
stiffness and current limit down): ``fails_from`` is the first value at which the design meets the spec on
fewer pairs than on the ideal arm (``ideal_pairs_meeting_spec``), ``hunts_from`` the first at which it keeps
a limit cycle.

On elastic joints a run starts with the motors where the controller holds them and the links at rest
below, where the gears hold them against gravity: the encoders cannot see the deflection, nor the play.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..config.drivetrain import Drivetrain
from ..config.schema import Scenario
from ..errors import DesignError, SimulationError, one_line
from ..model.linearize import LinearModel, linear_model
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.drivetrain_model import MakeDrivetrainModelDiagram, drivetrain_design, drivetrain_linear_model
from ..systems.kinds import controller_kinds, spec_for
from .margins import loop_margins, margins_entry
from .parallel import InlineExecutor, map_units
from .progress import progress_bar
from .sections import loop_sections
from .simulate import simulate_steps
from .suite import Case, ExperimentResult, design_entry, payload_head, state_feedback_case

#: The effects, each a case and a sweep.
EFFECTS = ("friction", "backlash", "elasticity", "motor_limits")
#: The cases: the ideal arm (the reference every case is read against), each effect, all of them.
CASES = ("ideal", *EFFECTS, "all")
#: The sweep of a friction compensation's model (its ``scale``) on the friction case.
FRICTION_MODEL = "friction_model"
#: Per effect: the sweep's field of ``drivetrain_experiment``, the drivetrain value it sets, and whether a
#: larger value is more severe.
SWEEPS = {
    "friction": ("coulomb_sweep_Nm", "coulomb_friction_Nm", True),
    "backlash": ("backlash_sweep_rad", "backlash_rad", True),
    "elasticity": ("stiffness_sweep_Nm_per_rad", "joint_stiffness_Nm_per_rad", False),
    "motor_limits": ("current_limit_sweep_A", "current_limit_A", False),
}


def case_drivetrain(settings, case: str, value: float | None = None) -> Drivetrain:
    """The drivetrain of ``case`` (one of :data:`CASES`) with the experiment's ``settings``; ``value``
    replaces the effect's swept value (:data:`SWEEPS`)."""
    three = lambda v: [float(v)] * 3  # noqa: E731 - the same value on every joint
    e = settings
    friction = dict(viscous_friction_Nm_s_per_rad=three(e.viscous_friction_Nm_s_per_rad),
                    coulomb_friction_Nm=three(e.coulomb_friction_Nm if value is None else value),
                    stiction_velocity_rad_per_s=three(e.stiction_velocity_rad_per_s))
    if case == "ideal":
        return Drivetrain()
    if case == "friction":
        return Drivetrain(**friction)
    if case == "backlash":
        return Drivetrain(joint_stiffness_Nm_per_rad=three(e.mesh_stiffness_Nm_per_rad),
                          backlash_rad=three(e.backlash_rad if value is None else value))
    if case == "elasticity":
        return Drivetrain(joint_stiffness_Nm_per_rad=three(e.joint_stiffness_Nm_per_rad if value is None else value))
    if case == "motor_limits":
        motor = e.motor if value is None else dataclasses.replace(e.motor, current_limit_A=three(value))
        return Drivetrain(motor=motor)
    if case == "all":
        friction["coulomb_friction_Nm"] = three(e.coulomb_friction_Nm)
        return Drivetrain(**friction, joint_stiffness_Nm_per_rad=three(e.joint_stiffness_Nm_per_rad),
                          backlash_rad=three(e.backlash_rad), motor=e.motor)
    raise ValueError(f"case: expected one of {', '.join(CASES)}, got {case!r}")  # a caller's bug


def limit_cycle(t, y, *, threshold: float) -> dict:
    """Whether the signals ``y`` (n, T) keep oscillating over the last quarter of ``t``, and how.

    Over that window each signal less its mean must swing by at least ``threshold`` (half its peak to
    peak), cross its mean at least four times (two periods), and swing as much in the window's second half
    as at least half what it does in the first (a decaying transient does not). The amplitude is the
    largest half peak-to-peak of such a signal; its period twice the mean time between its mean crossings.

    Returns
    -------
    dict
        ``limit_cycle`` (bool), ``amplitude_rad``, ``period_s`` and ``growth`` (the second half's swing over
        the first's: about 1 for a limit cycle, above 1 for a loop that is going unstable) (None without
        one), ``channel`` (0-based, or None).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 8.0, 8001)
    >>> out = limit_cycle(t, np.array([0.002 * np.sin(2 * np.pi * t / 0.5), np.exp(-t)]), threshold=1e-4)
    >>> out["limit_cycle"], round(out["amplitude_rad"], 6), round(out["period_s"], 3), out["channel"]
    (True, 0.002, 0.5, 0)
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    window = t >= t[0] + 0.75 * (t[-1] - t[0])
    tw = t[window]
    best = {"limit_cycle": False, "amplitude_rad": None, "period_s": None, "growth": None, "channel": None}
    half = tw.size // 2
    for j, signal in enumerate(y[:, window]):
        e = signal - signal.mean()
        amplitude = 0.5 * (e.max() - e.min())
        if amplitude < threshold or half < 2:
            continue
        first, second = e[:half], e[half:]
        growth = float((second.max() - second.min()) / (first.max() - first.min()))
        if growth < 0.5:
            continue
        s = np.signbit(e)
        k = np.nonzero(s[1:] != s[:-1])[0]
        if k.size < 4:
            continue
        # the crossing times, interpolated between the samples either side
        tc = tw[k] - e[k] * (tw[k + 1] - tw[k]) / (e[k + 1] - e[k])
        period = 2.0 * float(np.mean(np.diff(tc)))
        if best["amplitude_rad"] is None or amplitude > best["amplitude_rad"]:
            best = {"limit_cycle": True, "amplitude_rad": float(amplitude), "period_s": period, "growth": growth,
                    "channel": j}
    return best


@dataclass(frozen=True, kw_only=True)
class DrivetrainJob:
    """What every unit needs, picklable: the scenario (its simulation the experiment's), the design model,
    the designs (name, state feedback, the remedies' loop keywords) and the units (case or sweep, value,
    design index)."""

    scenario: Scenario
    model: LinearModel
    designs: tuple
    units: tuple


def drivetrain_units(settings) -> tuple[list, list]:
    """(the designs: (name, kind, remedy or None), the units (case or effect, value or None, design index))
    of the experiment's ``settings``: every case per kind and per remedy design, then every sweep value per
    swept kind, in growing severity."""
    e = settings
    kinds = list(e.designs if e.designs is not None else controller_kinds())
    kinds += [k for k in e.sweep_designs if k not in kinds]  # a swept design runs the cases too (the ideal one)
    designs = [(k, k, None) for k in kinds] + [(r.name, r.kind, r) for r in e.remedies]
    units = [(case, None, i) for case in CASES for i in range(len(designs))]
    swept = [kinds.index(k) for k in e.sweep_designs]
    for effect, (field_name, _, larger_worse) in SWEEPS.items():
        values = sorted(getattr(e, field_name), reverse=not larger_worse)
        units += [(effect, float(v), i) for v in values for i in swept]
    # what a wrong friction model costs: each friction-compensating remedy of a swept kind on the friction
    # case, its model scaled, in growing error (|log scale|)
    compensating = [i for i, (_, kind, r) in enumerate(designs)
                    if r is not None and r.friction_compensation is not None and kind in e.sweep_designs]
    scales = sorted(e.friction_scale_sweep, key=lambda v: (abs(math.log(v)), v))
    units += [(FRICTION_MODEL, float(v), i) for v in scales for i in compensating]
    return designs, units


def make_drivetrain_job(scenario: Scenario) -> DrivetrainJob:
    """The experiment's designs and units: every case per design, then every sweep value per design.

    Raises
    ------
    DesignError
        When a design cannot be done.
    """
    e = scenario.drivetrain_experiment
    model = linear_model(scenario, "drake", "equilibrium")
    named, units = drivetrain_units(e)
    sfs = {kind: state_feedback_case(model, scenario, kind).sf for kind in dict.fromkeys(k for _, k, _ in named)}
    designs = tuple((name, sfs[kind], {} if remedy is None else remedy.options()) for name, kind, remedy in named)
    run_scenario = dataclasses.replace(scenario, simulation=e.simulation)
    return DrivetrainJob(scenario=run_scenario, model=model, designs=designs, units=tuple(units))


def _pair_meets(p, spec, max_final_error_pct: float) -> bool:
    target = 1.0 if p["input"] == p["output"] else 0.0
    return (p["settled"] and p["settling_time_s"] <= spec.max_settling_time_s
            and p["overshoot_pct"] <= spec.max_overshoot_pct
            and abs(p["final_value"] - target) <= max_final_error_pct / 100.0)


def evaluate_unit(job: DrivetrainJob, index: int) -> tuple[dict, list | None]:
    """(JSON entry, the step runs or None) of unit ``index``: a run that fails or diverges is that unit's
    result (``status: failed`` and the reason). A pure function of its arguments."""
    case, value, i = job.units[index]
    name, sf, options = job.designs[i]
    s = job.scenario
    e = s.drivetrain_experiment
    options = dict(options)
    if case == FRICTION_MODEL:  # the friction case, the compensation's model scaled by the value
        arm = dataclasses.replace(s.arm, drivetrain=case_drivetrain(e, "friction"))
        options["friction_compensation"] = dataclasses.replace(options["friction_compensation"], scale=value)
    else:
        arm = dataclasses.replace(s.arm, drivetrain=case_drivetrain(e, case, value))
    entry = {"case" if value is None else "effect": case, "design": name}
    if value is not None:
        entry["value"] = value
    on_drivetrain = options.pop("design_model", "rigid") == "drivetrain"
    damping = options.pop("spring_damping", None)
    limits = loop_sections(s, "nonlinear")["torque_limits"]
    margins = None
    try:
        if on_drivetrain and arm.drivetrain.elastic():  # the design on the case's own 12-state model
            model12 = drivetrain_linear_model(arm, job.model.q0)
            sf = drivetrain_design(model12, sf.kind, spec=spec_for(sf.kind, s), rigid=sf, rigid_model=job.model,
                                   spring_damping=damping)
            cd = MakeDrivetrainModelDiagram(job.model, model12, sf, arm=arm, encoders=options["encoders"],
                                            torque_limits=limits)
            margins = drivetrain_model_margins(cd)
            entry["design_model"] = "drivetrain"
        else:
            if on_drivetrain:  # no springs: the drivetrain's model is the rigid one
                options = {"encoders": options["encoders"]}
                entry["design_model"] = "rigid (no springs)"
            cd = MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=arm, torque_limits=limits, **options)
        steps = simulate_steps(cd, s)
    except (SimulationError, DesignError) as exc:  # one unit's failure is its result; the others still run
        return {**entry, "status": "failed", "reason": one_line(exc)}, None
    pairs = steps.payload()["pairs"]
    runs = steps.runs
    final_error = max(abs(run.y[j, -1] - (run.amplitude if j == run.input - 1 else 0.0))
                      for run in runs for j in range(3))
    settling = [p["settling_time_s"] for p in pairs]
    cycles = [limit_cycle(run.t, run.y, threshold=e.limit_cycle_amplitude_rad) for run in runs]
    worst = max((c for c in cycles if c["limit_cycle"]), key=lambda c: c["amplitude_rad"], default=cycles[0])
    entry.update({
        "status": "ok",
        "pairs_meeting_spec": sum(_pair_meets(p, s.search, e.max_final_error_pct) for p in pairs),
        "pairs_settled_off_target": sum(p["settled"] and p["final_error_pct"] > e.max_final_error_pct for p in pairs),
        "max_final_error_rad": float(final_error),
        "max_settling_time_s": None if any(v is None for v in settling) else float(max(settling)),
        "max_overshoot_pct": float(max(p["overshoot_pct"] for p in pairs)),
        "limit_cycle": bool(worst["limit_cycle"]),
        "limit_cycle_amplitude_rad": worst["amplitude_rad"],
        "limit_cycle_period_s": worst["period_s"],
        "limit_cycle_growth": worst["growth"],
        "peak_torque_Nm": np.max([np.max(np.abs(r.u_applied), axis=1) for r in runs], axis=0).tolist(),
    })
    if margins is not None:
        entry["margins"] = margins
    if runs[0].motor_current is not None:
        entry["peak_current_A"] = np.max([np.max(np.abs(r.motor_current), axis=1) for r in runs], axis=0).tolist()
        entry["peak_voltage_V"] = np.max([np.max(np.abs(r.motor_voltage), axis=1) for r in runs], axis=0).tolist()
    return entry, runs


def evaluate_units(job: DrivetrainJob, indices) -> list:
    """:func:`evaluate_unit` of each of ``indices`` (a unit of parallel work); the runs kept for the cases
    only (the figures draw them), not for the sweeps' points."""
    out = []
    for k in indices:
        entry, runs = evaluate_unit(job, k)
        out.append((entry, runs if "case" in entry else None))
    return out


def run_drivetrain(job: DrivetrainJob, *, executor=None, progress: bool = False) -> tuple[dict, dict]:
    """Run every unit of ``job`` over ``executor`` (inline by default); (JSON parts, runs by case and design).

    The JSON parts: ``cases`` (per case, its drivetrain and one entry per design) and ``sweeps`` (per effect,
    the drivetrain field swept, its values in the order run, and per design its points with ``fails_from``
    and ``hunts_from``).
    """
    e = job.scenario.drivetrain_experiment
    bar = progress_bar(len(job.units), "drivetrain", "run", progress)
    units = [[k] for k in range(len(job.units))]
    results = []
    for part in map_units(executor or InlineExecutor(), evaluate_units, job, units,
                          kept="nothing of the experiment is kept; run it again"):
        results += part
        bar.update(len(part))
    bar.close()
    names = [d[0] for d in job.designs]
    cases, runs = {}, {}
    parameters = {**{effect: SWEEPS[effect][1] for effect in SWEEPS},
                  FRICTION_MODEL: "friction_compensation.scale (the model's factor)"}
    sweeps = {}
    for (effect, value, i) in job.units:
        if value is not None:
            sw = sweeps.setdefault(effect, {"parameter": parameters[effect], "values": [], "designs": {}})
            sw["designs"].setdefault(names[i], [])
    for (case, value, i), (entry, rec) in zip(job.units, results):
        if value is None:
            cases.setdefault(case, {"drivetrain": dataclasses.asdict(case_drivetrain(e, case)), "designs": []})
            cases[case]["designs"].append(entry)
            if rec is not None:
                runs.setdefault(case, {})[names[i]] = rec
        else:
            sw = sweeps[case]
            if value not in sw["values"]:
                sw["values"].append(value)
            sw["designs"][names[i]].append(entry)
    ideal = {d["design"]: d for d in cases["ideal"]["designs"]}
    for sw in sweeps.values():
        sw["designs"] = [{"name": n, "points": pts, **_thresholds(pts, ideal[n])} for n, pts in sw["designs"].items()]
    return {"cases": [{"name": c, **cases[c]} for c in CASES], "sweeps": sweeps}, runs


def _thresholds(points, ideal: dict) -> dict:
    """The first point (in the sweep's order of severity) at which the design meets the spec on fewer pairs
    than on the ideal arm, and the first at which it keeps a limit cycle."""
    met = ideal.get("pairs_meeting_spec", 0) if ideal["status"] == "ok" else 0
    fails = next((p["value"] for p in points if p["status"] != "ok" or p["pairs_meeting_spec"] < met), None)
    hunts = next((p["value"] for p in points if p["status"] == "ok" and p["limit_cycle"]), None)
    return {"ideal_pairs_meeting_spec": met, "fails_from": fails, "hunts_from": hunts}


def drivetrain_model_margins(cd) -> dict:
    """The multivariable disk margins of a design on the drivetrain's model (``cd`` from
    :func:`~arm_drake.systems.drivetrain_model.MakeDrivetrainModelDiagram`), on that model: the compensator
    ``x_hat' = (A - B K - L C) x_hat + L y``, ``u = -K x_hat`` against ``y = C x`` (the encoders' angles)."""
    import control as ct

    m, sf, L = cd.design_model, cd.design, cd.L
    A, B, C = (np.asarray(v, dtype=float) for v in (m.A, m.B, m.C))
    Kn = ct.ss(A - B @ sf.K - L @ C, L, sf.K, np.zeros((B.shape[1], C.shape[0])))
    P = ct.ss(A, B, C, np.zeros((C.shape[0], B.shape[1])))
    out = {}
    for point, Lsys in (("input", Kn * P), ("output", P * Kn)):
        names = [f"{'u' if point == 'input' else 'y'}{k + 1}" for k in range(Lsys.ninputs)]
        out[f"{point}_disk_margin"] = loop_margins(Lsys, names)["multivariable"]["disk_margin"]
    return out


def design_margins(job: DrivetrainJob) -> list:
    """Per design of ``job``, the multivariable disk margins at the plant input and output of the controller
    that runs (its disturbance observer among it), on the rigid design model at the operating point.

    The friction feedforward is left out: at rest its slope ``scale F_c / w`` cancels the drivetrain's own
    friction slope ``F_c / w_s`` (the same for the drivetrain's own model), which the rigid design model does
    not have; taken on that model alone it would read as a negative damping the arm never sees. The encoders'
    side changes nothing on the rigid model."""
    s = job.scenario
    out = []
    for name, sf, options in job.designs:
        if options.get("design_model") == "drivetrain":  # each elastic case's own model: in its units
            out.append({"input_disk_margin": None, "output_disk_margin": None,
                        "note": "on each elastic case's own model: in its entries"})
            continue
        kind = sf.kind or name
        entry, _ = margins_entry(job.model, Case(name=name, kind=kind, spec=None, sf=sf), plant="nonlinear",
                                 arm=s.arm, disturbance_observer=options.get("disturbance_observer"))
        out.append({"input_disk_margin": entry["input"]["multivariable"]["disk_margin"],
                    "output_disk_margin": entry["output"]["multivariable"]["disk_margin"]})
    return out


def best_designs(cases: list, margins: dict) -> list:
    """Per case, the design meeting the spec on the most pairs (ties: the larger disk margin at the plant
    input, then the smaller peak torque), with what it costs: its peak torque [N m] (per joint) and its disk
    margins (:func:`design_margins`)."""
    out = []
    for case in cases:
        ok = [d for d in case["designs"] if d["status"] == "ok"]
        if not ok:
            out.append({"case": case["name"], "design": None})
            continue
        def margin(d):  # a design on the drivetrain's model has the case's own
            m = d.get("margins") or margins[d["design"]]
            return {"input_disk_margin": m["input_disk_margin"], "output_disk_margin": m["output_disk_margin"]}

        best = min(ok, key=lambda d: (-d["pairs_meeting_spec"], -(margin(d)["input_disk_margin"] or 0.0),
                                      max(d["peak_torque_Nm"])))
        out.append({"case": case["name"], "design": best["design"], "pairs_meeting_spec": best["pairs_meeting_spec"],
                    "peak_torque_Nm": best["peak_torque_Nm"], **margin(best)})
    return out


def run_drivetrain_experiment(ctx):
    """``arm-drake experiment drivetrain``: the cases and sweeps of ``drivetrain_experiment`` for its designs
    and remedies (those of ``only`` among them), over the context's executor."""
    scenario = ctx.scenario
    if ctx.only is not None:
        e = scenario.drivetrain_experiment
        kinds = e.designs if e.designs is not None else controller_kinds()
        e = dataclasses.replace(e, designs=[k for k in kinds if k in ctx.only],
                                remedies=[r for r in e.remedies if r.name in ctx.only],
                                sweep_designs=[k for k in e.sweep_designs if k in ctx.only])
        scenario = dataclasses.replace(scenario, drivetrain_experiment=e)
    job = make_drivetrain_job(scenario)
    parts, runs = run_drivetrain(job, executor=ctx.executor, progress=ctx.progress)
    e = scenario.drivetrain_experiment
    head = payload_head("drivetrain", "nonlinear", job.model, scenario)
    head["spec"]["max_final_error_pct"] = e.max_final_error_pct
    margins = design_margins(job)
    remedies = {r.name: r for r in e.remedies}
    designs = []
    for (name, sf, options), m in zip(job.designs, margins):
        entry = design_entry(Case(name=name, kind=sf.kind or name, spec=None, sf=sf), job.model)
        remedy = remedies.get(name)
        if remedy is not None:
            entry["remedies"] = {k: v for k, v in dataclasses.asdict(remedy).items() if k != "kind"}
            if remedy.design_model == "drivetrain":  # the gains above are the rigid model's; each case's own
                entry["design_model"] = "drivetrain (each elastic case's 12-state model; rigid cases: the rigid one)"
        designs.append({**entry, "margins": m})
    payload = {**head, "step_rad": job.scenario.simulation.nonlinear_step, "t_final_s": e.simulation.t_final,
               "designs": designs, **parts,
               "best": best_designs(parts["cases"], {d["name"]: d["margins"] for d in designs}),
               "margins_note": "multivariable disk margins of the controller that runs (its disturbance observer "
                               "among it) on the rigid design model; a friction feedforward is left out (at rest "
                               "its slope cancels the friction's, which that model does not have)"}
    return ExperimentResult(payload, {"drivetrain": runs})


__all__ = ["CASES", "EFFECTS", "FRICTION_MODEL", "SWEEPS", "DrivetrainJob", "best_designs", "case_drivetrain", "design_margins", "drivetrain_units", "evaluate_unit", "evaluate_units",
           "limit_cycle", "make_drivetrain_job", "run_drivetrain", "run_drivetrain_experiment"]
