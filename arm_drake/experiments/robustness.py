"""Monte Carlo robustness: designs made on the nominal arm, simulated on perturbed ones.

Sample k is a perturbed arm drawn from ``(robustness.seed, k)`` alone
(``numpy.random.default_rng([seed, k])``, every family's 3 values drawn in a
fixed order whatever the spreads), so a sample is the same whatever the
executor, the number of workers, the block size or the other samples.  Each
sample runs the three reference steps (and optionally the scenario's
disturbance) on the nonlinear ``MultibodyPlant`` for every design.

Parameters reach the plant two ways (``parameter_paths`` in the output): the
masses, centres of mass, link and rotor inertias and gear ratios are written
into the plant's Context (:func:`~arm_drake.model.plant.SetArmParameters`),
so one diagram per design serves every sample; a link length moves a joint's
frame, so a sample with perturbed lengths rebuilds its diagrams.

The unit of parallel work is :func:`evaluate_block`, a pure function of a
picklable :class:`SweepJob` and the sample indices: mapped over a local
process pool or a Dask client's executor, it gives identical results.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import pickle
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..boundary import count, instance
from ..config.arm import ArmParameters
from ..config.disturbance import Disturbance, check_disturbance_horizon
from ..config.robustness import DRIVETRAIN_PARAMETERS, Uncertainty
from ..config.schema import UNCERTAIN_PARAMETERS, Scenario, validate_arm
from ..errors import ArgumentError, ArmDrakeError, ConfigError, SimulationError, one_line
from ..fileio import (
    check_output_dir,
    check_replaceable_dir,
    remove_stale_temporaries,
    write_bytes_atomic,
    write_text_atomic,
    writer_lock,
)
from ..model.linearize import LinearModel, linear_model
from ..model.plant import CONTEXT_PARAMETERS, SetArmParameters, needs_rebuild
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.kinds import design_state_feedback_of, spec_for
from .disturbance import disturbance_metrics
from .integrator import simulator_config_of, simulator_fields
from .metrics import DEFAULT_MAX_FINAL_ERROR_PCT, PAIRS, settling_verdict
from .parallel import map_units
from .sections import check_sections
from .simulate import run_step, simulate_all

_log = logging.getLogger("arm_drake.robustness")

#: Lower truncation of a perturbed mass, length or inertia, as a fraction of its nominal value.
MIN_FACTOR = 0.05
#: Points per response kept for the envelope plot.
TRACE_POINTS = 121
#: Step metrics per design and pair kept per sample.
PAIR_COUNT = 9


@dataclass(frozen=True, kw_only=True)
class SweepJob:
    """What every block needs, picklable (no Drake objects): the nominal arm, the designs, the settings.

    Attributes
    ----------
    arm : Arm
        Nominal parameters.
    uncertainty : Uncertainty
    seed : int
    model : LinearModel
        The nominal linearization at the equilibrium (the designs' operating point).
    designs : tuple of (str, StateFeedbackDesign)
    simulation : dict
        ``t_final``, ``log_period``, ``nonlinear_step``, ``divergence_bound`` and ``simulator`` (a dict of
        Drake's ``SimulatorConfig`` fields).
    spec : tuple (max overshoot %, max settling s)
    disturbance : Disturbance or None
    """

    arm: ArmParameters
    uncertainty: Uncertainty
    seed: int
    model: LinearModel
    designs: tuple
    simulation: dict
    spec: tuple
    disturbance: Disturbance | None = None


def simulation_fields(sim) -> dict:
    """A ``Simulation`` section as a plain dict a worker can take: ``t_final``, ``log_period``,
    ``nonlinear_step``, ``divergence_bound`` and ``simulator`` (:func:`simulator_fields`)."""
    return {"t_final": sim.t_final, "log_period": sim.log_period, "nonlinear_step": sim.nonlinear_step,
            "divergence_bound": sim.divergence_bound, "simulator": simulator_fields(sim.simulator)}


def sample_arm(nominal, uncertainty, seed: int, k: int):
    """Sample ``k``'s arm, drawn from ``(seed, k)`` alone.

    Returns
    -------
    arm : Arm
    factors : ndarray (10, 3)
        value / nominal per parameter family (``UNCERTAIN_PARAMETERS`` order) and joint, after truncation.
    truncated : ndarray (7, 3) of bool
    """
    rng = np.random.default_rng([int(seed), int(k)])
    if uncertainty.distribution == "normal":
        draws = rng.standard_normal((len(UNCERTAIN_PARAMETERS), 3))
    else:
        draws = rng.uniform(-1.0, 1.0, (len(UNCERTAIN_PARAMETERS), 3))
    spreads = np.array([getattr(uncertainty, p) for p in UNCERTAIN_PARAMETERS])[:, None]
    factors = 1.0 + spreads * draws
    truncated = np.zeros_like(factors, dtype=bool)
    values = {}
    for r, name in enumerate(UNCERTAIN_PARAMETERS):
        nominal_v = _nominal(nominal, name)
        v = nominal_v * factors[r]
        if name == "gear_ratios":
            low = np.ones(3)  # the report's rotor model needs k >= 1
        elif name in ("com_distances", *DRIVETRAIN_PARAMETERS):
            low = np.zeros(3)
        else:
            low = MIN_FACTOR * nominal_v
        cut = v < low
        v = np.where(cut, low, v)
        truncated[r] |= cut
        values[name] = v
    # a centre of mass stays inside its (perturbed) link
    a = values["link_lengths"]
    r = UNCERTAIN_PARAMETERS.index("com_distances")
    over = values["com_distances"] > a
    values["com_distances"] = np.where(over, a, values["com_distances"])
    truncated[r] |= over
    for row, name in enumerate(UNCERTAIN_PARAMETERS):
        nominal_v = _nominal(nominal, name)
        factors[row] = np.divide(values[name], nominal_v, out=np.ones(3), where=nominal_v != 0)
    as_list = {n: [float(x) for x in values[n]] for n in UNCERTAIN_PARAMETERS}
    drivetrain = dataclasses.replace(nominal.drivetrain, **{n: as_list.pop(n) for n in DRIVETRAIN_PARAMETERS})
    arm = dataclasses.replace(nominal, **as_list, drivetrain=drivetrain)
    return arm, factors, truncated


def _nominal(arm, name: str) -> np.ndarray:
    """The nominal values of the uncertain parameter ``name``: the arm's, or its drivetrain's."""
    owner = arm.drivetrain if name in DRIVETRAIN_PARAMETERS else arm
    return np.asarray(getattr(owner, name), dtype=float)


class _Runner:
    """The designs' closed-loop diagrams for one set of link lengths, built once and reused."""

    def __init__(self, job: SweepJob, arm):
        # a model-based controller keeps the nominal arm it was designed for; only the plant is perturbed
        self.loops = [(name, MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=arm, controller_arm=job.arm))
                      for name, sf in job.designs]
        self.disturbed = []
        if job.disturbance is not None:
            self.disturbed = [MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=arm, controller_arm=job.arm,
                                                    disturbance=job.disturbance, t_final=job.simulation["t_final"])
                              for _, sf in job.designs]


@lru_cache(maxsize=4)
def _nominal_runner(job_bytes: bytes) -> _Runner:
    # one per worker process and job: the diagrams every sample with nominal link lengths reuses
    job = pickle.loads(job_bytes)
    return _Runner(job, job.arm)


def _setup_for(cd, arm):
    plant = cd.loop.plant

    def setup(root):
        SetArmParameters(plant, plant.GetMyMutableContextFromRoot(root), arm)

    return setup


def sample_payload(job: SweepJob, k: int, seed: int, *,
                   max_final_error_pct: float = DEFAULT_MAX_FINAL_ERROR_PCT) -> dict:
    """Sample ``k`` alone, as the sweep computes it (it depends on (seed, k) only), as one JSON object: its
    parameters over the nominal ones and, per design, the pairs' metrics (None where a pair has no number:
    unsettled, diverged or invalid), each with its verdict (``settling``: off target beyond
    ``max_final_error_pct`` % of the step), and the peak torques."""
    import math

    rec = evaluate_sample(job, k)

    def finite(v):  # an unsettled pair (inf) or a diverged or invalid run (inf, nan) has no number
        return float(v) if math.isfinite(v) else None

    def verdict(d, p):  # the steps' one wording (sse is per unit step)
        sse = rec["sse"][d, p]
        return settling_verdict(bool(math.isfinite(rec["settling"][d, p])), 100.0 * sse if math.isfinite(sse)
                                else math.inf, max_final_error_pct)

    return {"k": k, "seed": seed, "valid": bool(rec["valid"]), "reason": rec["reason"],
            "parameters": dict(zip(parameter_names(), rec["factors"].ravel().tolist())),
            "designs": [{"name": name, "diverged": bool(rec["diverged"][d]),
                         "pairs": [{"input": i, "output": j, "overshoot_pct": finite(rec["overshoot"][d, p]),
                                    "settled": bool(math.isfinite(rec["settling"][d, p])),
                                    "settling_time_s": finite(rec["settling"][d, p]),
                                    "steady_state_error": finite(rec["sse"][d, p]),
                                    "final_error_pct": finite(100.0 * rec["sse"][d, p]),
                                    "settling": verdict(d, p)}
                                   for p, (i, j) in enumerate(PAIRS)],
                         "peak_torque_Nm": rec["peak_u"][d].tolist()}
                        for d, (name, _) in enumerate(job.designs)]}


def evaluate_sample(job: SweepJob, k: int) -> dict:
    """Sample ``k``: its parameters and, per design, its step metrics, peak torques and traces.

    Returns
    -------
    dict
        ``k``, ``factors`` (7, 3), ``truncated`` (7, 3), ``valid``, ``reason``, ``rebuilt``, and per design
        arrays ``overshoot`` (9), ``settling`` (9, inf when not settled), ``sse`` (9), ``peak_u`` (3),
        ``traces`` (9, TRACE_POINTS), ``diverged``; with a disturbance ``dist_peak`` (3), ``dist_final`` (3).
    """

    arm, factors, truncated = sample_arm(job.arm, job.uncertainty, job.seed, k)
    D = len(job.designs)
    out = {"k": int(k), "factors": factors, "truncated": truncated, "valid": True, "reason": "", "rebuilt": False,
           "overshoot": np.full((D, PAIR_COUNT), np.nan), "settling": np.full((D, PAIR_COUNT), np.nan),
           "sse": np.full((D, PAIR_COUNT), np.nan), "peak_u": np.full((D, 3), np.nan),
           "traces": np.full((D, PAIR_COUNT, TRACE_POINTS), np.nan), "diverged": np.zeros(D, dtype=bool),
           "dist_peak": np.full((D, 3), np.nan), "dist_final": np.full((D, 3), np.nan)}
    try:
        validate_arm(arm)
    except ArmDrakeError as exc:  # a non-physical body: counted, not simulated
        out["valid"], out["reason"] = False, one_line(exc)
        return out
    if needs_rebuild(arm, job.arm):
        runner, out["rebuilt"] = _Runner(job, arm), True
    else:
        runner = _nominal_runner(pickle.dumps(job))
    sim = job.simulation
    config = simulator_config_of(sim["simulator"])
    amp = sim["nonlinear_step"]
    t_trace = np.linspace(0.0, sim["t_final"], TRACE_POINTS)
    for d, (_, cd) in enumerate(runner.loops):
        try:
            res = simulate_all(cd, amp, sim["t_final"], simulator_config=config, log_period=sim["log_period"],
                               divergence_bound=sim["divergence_bound"], setup=_setup_for(cd, arm))
        except SimulationError:
            out["diverged"][d] = True
            out["overshoot"][d] = out["settling"][d] = np.inf
            continue
        for p, (i, j) in enumerate(PAIRS):
            m = res.metrics[(i, j)]
            out["overshoot"][d, p] = m.overshoot_pct
            out["settling"][d, p] = m.settling_time_s
            out["sse"][d, p] = m.steady_state_error
            run = res.runs[i - 1]
            out["traces"][d, p] = np.interp(t_trace, run.t, run.y[j - 1] / amp)
        out["peak_u"][d] = np.max(np.stack([np.max(np.abs(r.u), axis=1) for r in res.runs]), axis=0)
    for d, cd in enumerate(runner.disturbed):
        try:
            run = run_step(cd, 1, 0.0, sim["t_final"], simulator_config=config, log_period=sim["log_period"],
                           divergence_bound=sim["divergence_bound"], setup=_setup_for(cd, arm))
        except SimulationError:
            out["diverged"][d] = True
            continue
        met = disturbance_metrics(run, job.disturbance.start_s, job.disturbance.shape)
        out["dist_peak"][d] = met.peak_deviation_rad
        out["dist_final"][d] = met.final_deviation_rad
    return out


def evaluate_block(job: SweepJob, ks) -> dict:
    """Samples ``ks`` stacked into arrays (leading axis: sample); a pure function of its arguments."""
    instance(job, SweepJob, "evaluate_block(job)", "a SweepJob (arm_drake.make_job)")
    ks = [int(k) for k in ks]
    if not ks or min(ks) < 0:
        raise ArgumentError(f"evaluate_block(ks): expected sample indices >= 0, at least one, got {ks}")
    rows = [evaluate_sample(job, k) for k in ks]
    return {key: np.stack([np.asarray(r[key]) for r in rows]) for key in rows[0]}


def make_job(scenario: Scenario) -> SweepJob:
    """Design the scenario's ``robustness.designs`` on the nominal model at the gravity-compensated equilibrium.

    Raises
    ------
    ConfigError
        For a section the sweep does not apply (a sampled ``implementation``), before any work.

    Examples
    --------
    >>> import arm_drake as ad
    >>> job = ad.make_job(ad.default_scenario())
    >>> [name for name, _ in job.designs], job.simulation["t_final"]
    (['pole_placement'], 4.0)
    """
    check_sections(scenario, "robustness")
    rb = scenario.robustness
    if rb.disturbance:  # before any sample: the sweep's runs must see the disturbance start
        check_disturbance_horizon(scenario.disturbance, rb.simulation.t_final, "robustness.simulation.t_final")
    sim = rb.simulation
    model = linear_model(scenario, "drake", "equilibrium")
    designs = tuple((kind, design_state_feedback_of(model, spec_for(kind, scenario), name_errors=True))
                    for kind in rb.designs)
    simulation = simulation_fields(sim)
    # no torque limits in a sweep (check_sections refuses arm.effort_limits): they would hide the parameter effect
    return SweepJob(arm=scenario.arm, uncertainty=rb.uncertainty, seed=rb.seed, model=model, designs=designs,
                    simulation=simulation, spec=(scenario.search.max_overshoot_pct, scenario.search.max_settling_time_s),
                    disturbance=scenario.disturbance if rb.disturbance else None)


# --- the sweep: blocks over an executor, written whole as they come, resumable --------------------
def job_fingerprint(job: SweepJob) -> str:
    """A digest of everything a sample's result depends on (not the number of samples)."""
    import hashlib

    # pickle of plain dataclasses and arrays: the same job gives the same bytes in any process
    return hashlib.sha256(pickle.dumps(job, protocol=4)).hexdigest()


def block_ranges(samples: int, block: int) -> list[range]:
    """Samples 0..samples-1 in blocks of ``block`` (the last may be shorter)."""
    return [range(i, min(i + block, samples)) for i in range(0, samples, block)]


def _block_name(r: range) -> str:
    return f"block_{r.start:07d}_{r.stop:07d}.npz"


def _block_digest(fingerprint: str, arrays: dict) -> str:
    import hashlib

    h = hashlib.sha256(fingerprint.encode())
    for key in sorted(arrays):
        v = np.ascontiguousarray(arrays[key])
        h.update(f"{key}|{v.dtype.str}|{v.shape}|".encode())
        h.update(v.tobytes())
    return h.hexdigest()


def _save_block(path, arrays: dict, fingerprint: str) -> None:
    """A block file whole or not at all, carrying the job's fingerprint and a SHA-256 of its arrays."""
    import io

    buf = io.BytesIO()
    np.savez(buf, **arrays, __fingerprint__=np.array(fingerprint),
             __sha256__=np.array(_block_digest(fingerprint, arrays)))
    write_bytes_atomic(path, buf.getvalue())


def _load_block(path, fingerprint: str, r: range) -> tuple[dict | None, str]:
    """(arrays, "") for a sound block of this job and these samples, else (None, why it is not)."""
    import zipfile

    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        return None, f"not a readable block ({one_line(exc)[:80]})"
    stored_fp, digest = arrays.pop("__fingerprint__", None), arrays.pop("__sha256__", None)
    if stored_fp is None or digest is None:
        return None, "no checksum (an older or foreign file)"
    if str(stored_fp) != fingerprint:
        return None, "computed for another configuration"
    if str(digest) != _block_digest(fingerprint, arrays):
        return None, "its checksum does not match its contents"
    k = arrays.get("k")
    if k is None or k.shape != (len(r),) or k.tolist() != list(r) or any(
            v.ndim == 0 or v.shape[0] != len(r) for v in arrays.values()):
        return None, f"does not hold samples {r.start}..{r.stop - 1}"
    return arrays, ""


def check_sweep_folder(out_dir, name: str = "--out"):
    """Raise a ConfigError unless ``out_dir`` can hold a sweep: ``blocks/`` a folder, ``run.json`` a file,
    ``summary/`` a folder a run may replace (checked before any work)."""
    out_dir = check_output_dir(out_dir, name)
    blocks, run_file = Path(out_dir) / "blocks", Path(out_dir) / "run.json"
    check_output_dir(blocks, name)
    if run_file.is_symlink() or (run_file.exists() and not run_file.is_file()):
        raise ConfigError(f"{name}: {run_file} is not a file; expected the sweep's run.json or nothing there")
    check_replaceable_dir(Path(out_dir) / "summary", name)
    return Path(out_dir)


@dataclass
class Sweep:
    """A finished sweep: per-sample arrays (leading axis: sample k) and how they were obtained."""

    job: SweepJob
    arrays: dict
    computed: int
    reused: int


def run_sweep(job: SweepJob, samples: int, *, block: int, executor, out_dir=None, progress: bool = False) -> Sweep:
    """Evaluate samples 0..samples-1 in blocks mapped over ``executor`` (results in sample order).

    With ``out_dir`` every finished block is written there whole
    (``blocks/block_<start>_<stop>.npz``, atomically, in order) beside
    ``run.json`` (the job's fingerprint); a rerun into the same folder loads the
    blocks already there and computes only the others.  A folder holding a run
    of another job is refused.

    Raises
    ------
    ConfigError
        ``--out`` holds another configuration's run.

    Examples
    --------
    >>> import arm_drake as ad
    >>> job = ad.make_job(ad.default_scenario())
    >>> with ad.InlineExecutor() as ex:
    ...     sweep = ad.run_sweep(job, 2, block=2, executor=ex)
    >>> sweep.arrays["k"].tolist(), sweep.computed
    ([0, 1], 2)
    """
    instance(job, SweepJob, "run_sweep(job)", "a SweepJob (arm_drake.make_job)")
    count(samples, "run_sweep(samples)", "a number of samples")
    count(block, "run_sweep(block)", "samples per block")
    ranges = block_ranges(samples, block)
    if out_dir is None:
        return _sweep(job, ranges, {}, executor, None, None, progress)
    out_dir = check_sweep_folder(out_dir)
    blocks_dir = out_dir / "blocks"
    with writer_lock(blocks_dir, "--out"):  # the whole run: a second run on this folder is refused at once
        blocks_dir.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(blocks_dir, ".block_")  # what a killed run was writing
        fp = job_fingerprint(job)
        run_file = out_dir / "run.json"
        if run_file.exists():
            try:
                previous = json.loads(run_file.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                previous = None
            if not isinstance(previous, dict):
                raise ConfigError(f"--out: {run_file} is damaged (not the JSON a sweep writes); expected it "
                                  "removed to start this folder afresh")
            if previous.get("fingerprint") != fp or previous.get("block") != block:
                raise ConfigError(f"--out: {out_dir} holds a robustness run of another configuration or block "
                                  "size; expected an empty folder or the same configuration to resume")
        else:
            write_text_atomic(run_file, json.dumps({"fingerprint": fp, "block": block}) + "\n")
        done: dict = {}
        for r in ranges:
            path = blocks_dir / _block_name(r)
            if path.exists() or path.is_symlink():
                arrays, why = _load_block(path, fp, r)
                if arrays is None:
                    _log.warning("%s: %s; computing its samples again", path, why)
                else:
                    done[r.start] = arrays
        return _sweep(job, ranges, done, executor, blocks_dir, fp, progress)


def _sweep(job, ranges, done, executor, blocks_dir, fp, progress) -> Sweep:
    todo = [r for r in ranges if r.start not in done]
    samples = ranges[-1].stop if ranges else 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=samples, initial=samples - sum(len(r) for r in todo), desc="robustness",
                   unit="sample", mininterval=0.5)
    try:
        for r, arrays in zip(todo, _mapped(executor, job, todo, blocks_dir)):
            if blocks_dir is not None:
                _save_block(blocks_dir / _block_name(r), arrays, fp)
            done[r.start] = arrays
            if bar is not None:
                bar.update(len(r))
    finally:
        if bar is not None:
            bar.close()
    ordered = [done[r.start] for r in ranges]
    arrays = {k: np.concatenate([b[k] for b in ordered]) for k in ordered[0]}
    return Sweep(job, arrays, sum(len(r) for r in todo), samples - sum(len(r) for r in todo))


def _mapped(executor, job, todo, blocks_dir):
    """The blocks' results in order; a worker or scheduler lost on the way is one line (finished blocks kept)."""
    kept = (f"the finished blocks are kept in {blocks_dir} and a rerun computes only the rest"
            if blocks_dir is not None else "expected --out DIR to keep finished blocks across runs")
    return map_units(executor, evaluate_block, job, [list(r) for r in todo], kept=kept)


# --- summaries ---------------------------------------------------------------------------------------
def parameter_names() -> list[str]:
    """``link_masses[1]``, ... : the 30 scalar parameters in the factors' order."""
    return [f"{p}[{j + 1}]" for p in UNCERTAIN_PARAMETERS for j in range(3)]


def sample_metrics(arrays: dict, d: int) -> dict:
    """Per sample for design ``d``: the worst pair's overshoot and settling, the worst diagonal steady-state
    error, the peak absolute torque, and spec_ratio = max(overshoot / spec, settling / spec) (<= 1 meets)."""
    diag = [0, 4, 8]
    return {"max_overshoot_pct": np.max(arrays["overshoot"][:, d], axis=1),
            "max_settling_time_s": np.max(arrays["settling"][:, d], axis=1),
            "max_steady_state_error": np.max(arrays["sse"][:, d][:, diag], axis=1),
            "peak_torque_Nm": np.max(arrays["peak_u"][:, d], axis=1)}


def _stats(v: np.ndarray) -> dict:
    finite = v[np.isfinite(v)]
    if finite.size == 0:
        return {"median": None, "p95": None, "worst": None, "n_not_finite": int(v.size)}
    # a value that is not finite (a pair that never settled, a run that diverged) is worse than any finite one
    q = np.quantile(np.where(np.isfinite(v), v, np.inf), [0.5, 0.95], method="higher")
    as_num = [float(x) if np.isfinite(x) else None for x in q]
    worst = float(np.max(finite)) if finite.size == v.size else None
    return {"median": as_num[0], "p95": as_num[1], "worst": worst, "n_not_finite": int(v.size - finite.size)}


def summarize(sweep: Sweep) -> dict:
    """The ``--json`` object: per design the fraction meeting the spec, distributions, the worst sample
    (index, parameters, metrics) and each parameter's Spearman rank correlation with the spec ratio.

    Examples
    --------
    >>> import arm_drake as ad
    >>> job = ad.make_job(ad.default_scenario())
    >>> with ad.InlineExecutor() as ex:
    ...     summary = ad.summarize(ad.run_sweep(job, 2, block=2, executor=ex))
    >>> summary["samples"], summary["designs"][0]["name"]
    (2, 'pole_placement')
    """
    from scipy.stats import spearmanr


    job, a = sweep.job, sweep.arrays
    max_os, max_ts = job.spec
    valid = a["valid"].astype(bool)
    names = parameter_names()
    factors = a["factors"].reshape(a["factors"].shape[0], -1)
    varied = [i for i in range(factors.shape[1]) if np.ptp(factors[valid, i]) > 0] if valid.any() else []
    truncated = a["truncated"].reshape(a["truncated"].shape[0], -1).sum(axis=0)
    designs = []
    for d, (name, _) in enumerate(job.designs):
        m = sample_metrics(a, d)
        ratio = np.maximum(m["max_overshoot_pct"] / max_os, m["max_settling_time_s"] / max_ts)
        ratio = np.where(np.isnan(ratio), np.inf, ratio)
        meets = valid & (ratio <= 1.0)
        entry = {"name": name, "fraction_meeting_spec": float(meets[valid].mean()) if valid.any() else None,
                 "n_meeting_spec": int(meets.sum()), "n_diverged": int(a["diverged"][:, d].sum()),
                 "distributions": {k: _stats(v[valid]) for k, v in m.items()}}
        if valid.any():
            idx = np.nonzero(valid)[0]
            w = int(idx[np.argmax(np.where(np.isfinite(ratio[idx]), ratio[idx], np.finfo(float).max))])
            entry["worst_sample"] = {
                "k": int(a["k"][w]), "spec_ratio": float(ratio[w]) if np.isfinite(ratio[w]) else None,
                "parameters": {n: float(v) for n, v in zip(names, factors[w])},
                "metrics": {k: (float(v[w]) if np.isfinite(v[w]) else None) for k, v in m.items()}}
            corr = {}
            y = np.where(np.isfinite(ratio[valid]), ratio[valid], 1e300)
            for i in varied:
                x = factors[valid, i]
                # a rank correlation with a constant (every sample unsettled, or one sample) is undefined: None,
                # rather than scipy's ConstantInputWarning on stderr
                rho = spearmanr(x, y).statistic if np.ptp(x) > 0 and np.ptp(y) > 0 else np.nan
                corr[names[i]] = None if not np.isfinite(rho) else float(rho)
            entry["rank_correlation_with_spec_ratio"] = corr
            ranked = sorted((abs(v), k) for k, v in corr.items() if v is not None)
            entry["most_influential_parameter"] = ranked[-1][1] if ranked else None
        if job.disturbance is not None:
            entry["disturbance"] = {"peak_deviation_rad": _stats(np.max(a["dist_peak"][valid, d], axis=1)),
                                    "final_deviation_rad": _stats(np.max(a["dist_final"][valid, d], axis=1))}
        designs.append(entry)
    paths = {p: ("context" if p in CONTEXT_PARAMETERS else "rebuild") for p in UNCERTAIN_PARAMETERS}
    return {"experiment": "robustness", "plant": "nonlinear",
            # the designs are made on the nominal arm's model (make_job), and run on each sample
            "model": {"source": job.model.source, "at": job.model.at}, "samples": int(a["k"].size),
            "seed": job.seed,
            "n_valid": int(valid.sum()), "invalid_samples": [int(k) for k in a["k"][~valid]],
            "n_rebuilt": int(a["rebuilt"].sum()), "parameter_paths": paths,
            "uncertainty": dataclasses.asdict(job.uncertainty),
            "truncated": {n: int(c) for n, c in zip(names, truncated) if c},
            "spec": {"max_overshoot_pct": max_os, "max_settling_time_s": max_ts},
            "computed_samples": sweep.computed, "reused_samples": sweep.reused, "designs": designs}


__all__ = ["MIN_FACTOR", "Sweep", "SweepJob", "block_ranges", "check_sweep_folder", "evaluate_block", "evaluate_sample", "job_fingerprint",
           "make_job", "parameter_names", "run_sweep", "sample_arm", "sample_metrics", "sample_payload", "simulation_fields", "simulator_config_of", "simulator_fields", "summarize"]
