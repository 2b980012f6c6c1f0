"""The ``arm-drake`` command line.

Only ``argparse`` and the shared names are imported at start-up; each command
imports what it needs, so ``arm-drake --help`` costs little more than Python.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from .config.constants import POINTS, SOURCES
from .experiments.registry import experiment, experiment_names
from .errors import STOP, ArmDrakeError, ConfigError


#: The disturbance ``animate`` shows by default [N m] (the experiment's 1 N m is invisible on screen).
ANIMATION_TORQUE_NM = 10.0

#: Said once above a table of input-output pairs.
PAIR_NOTE = "pair i-j: a step on reference input i, seen on output j (joint angle j); metrics per unit step"


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so every cleanup runs as for Ctrl-C."""


def _on_sigterm(signum, frame):
    STOP["asked"] = Terminated  # kept: raised again should a library swallow the first (errors.raise_if_stopped)
    raise Terminated()


def _on_sigint(signum, frame):
    STOP["asked"] = KeyboardInterrupt
    raise KeyboardInterrupt()


class OneLineParser(argparse.ArgumentParser):
    """argparse whose refusals are one line, as every other refusal of arm-drake is: the error, what was
    expected where argparse knows it, and where the usage is (status 2)."""

    def error(self, message):
        hint = ""
        if "invalid int value" in message:
            hint = "; expected a whole number"
        elif "invalid float value" in message:
            hint = "; expected a number"
        self.exit(2, f"{self.prog}: error: {message}{hint} (see {self.prog} --help)\n")


def _scenario(args):
    """The scenario of ``--config``, ``--scenario`` and ``--set``, loaded once (:func:`main` loads it before the
    command, so a bad configuration is refused before anything heavy is imported)."""
    if getattr(args, "loaded_scenario", None) is None:
        from .config.load import load_scenario

        args.loaded_scenario = load_scenario(args.config, args.scenario, args.set)
    return args.loaded_scenario


def _used(source: str, at: str, plant: str) -> dict:
    """What a command ran on, for its JSON: the model source, the operating point, the plant."""
    return {"source": source, "at": at, "plant": plant}


def _used_line(source: str, at: str, plant: str) -> str:
    """The same, as the first line of a command's text output."""
    point = {"report": "the report's point (tau = 0, not an equilibrium)",
             "equilibrium": "the gravity-compensated equilibrium u0 = g(q0)"}.get(at, at)
    return f"model {source} at {point}; {plant} plant"


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE",
                   help="YAML scenario merged over the defaults (with --scenario: a file of named scenarios)")
    p.add_argument("--scenario", metavar="NAME",
                   help="a named scenario of --config, or of the packaged scenarios.yaml")
    p.add_argument("--set", metavar="YAML", action="append",
                   help="YAML merged last, e.g. --set 'arm: {gravity: 1.62}' (repeatable)")


#: Why each command's default model source is what it is (the defaults differ between commands).
SOURCE_WHY = {"eq15": "the report's printed model, which the report's own search and Fig5 used",
              "drake": "Drake's linearization of the URDF, the corrected model"}


def _source(p: argparse.ArgumentParser, default: str = "drake") -> None:
    p.add_argument("--source", choices=SOURCES, default=default,
                   help=f"linear model to use (default {default}: {SOURCE_WHY[default]})")


def _check_figures() -> None:
    """Before any work of a command that writes figures: Matplotlib must import (it refuses an invalid
    ``MPLBACKEND`` at import, which would otherwise fail after the work). The figures themselves need no
    backend (they are written to files without pyplot)."""
    import os

    try:
        import matplotlib  # noqa: F401
    except ValueError:
        raise ConfigError(f"MPLBACKEND: {os.environ.get('MPLBACKEND')!r} is not a Matplotlib backend; expected a "
                          "valid one such as Agg, or MPLBACKEND unset (figures are written to files)") from None


def _json(payload) -> None:
    from .report.tables import to_json

    print(to_json(payload))


def cmd_model(args) -> int:
    from .design.analysis import analyze
    from .model.linearize import linear_model
    from .report.tables import format_table, model_payload, model_text, versus_rows

    if args.markdown and not args.versus:
        raise ConfigError("--markdown: formats the --versus table; expected --versus SOURCE with it")
    cfg = _scenario(args)
    m = linear_model(cfg, args.source, args.at)
    if args.versus:
        other = linear_model(cfg, args.versus, args.at)
        rows = versus_rows(m, other)
        if args.json:
            _json({"a": args.source, "b": args.versus, "at": args.at,
                   "rows": [{"quantity": r[0], "a": r[1], "b": r[2], "b_minus_a": r[3]} for r in rows]})
        else:
            print(format_table(["quantity", args.source, args.versus, "difference"], rows, markdown=args.markdown))
        return 0
    an = analyze(m.A, m.B, m.C)
    if args.json:
        _json(model_payload(m, an))
    else:
        print(model_text(m, an))
    return 0


def cmd_search(args) -> int:
    from .experiments.parallel import check_workers
    from .fileio import check_output_file
    from .model.linearize import linear_model
    from .experiments.closed_loops import check_sections
    from .search import search

    workers, note = check_workers(args.workers)
    if note:
        print(f"arm-drake: {note}", file=sys.stderr)
    if args.csv:
        check_output_file(args.csv, "--csv")
    cfg = _scenario(args)
    check_sections(cfg, "search")
    if args.placement:
        cfg.search.placement = args.placement
    model = linear_model(cfg, args.source, args.at)
    res = search(model, cfg.search, args.csv, progress=not (args.no_progress or args.json), fast=not args.slow, workers=workers,
                 allow_large=args.allow_large)
    if args.json:
        _json({**res.payload(), **_used(args.source, model.at, "linear")})
        return 0
    from .report.tables import format_table

    print(_used_line(args.source, model.at, "linear"))
    print(res.message)
    print(f"placement: {res.placement}")
    print(PAIR_NOTE)
    print(format_table(["pair", "overshoot %", "settling s"],
                       [[f"{p['input']}-{p['output']}", p["overshoot_pct"], p["settling_time_s"]]
                        for p in res.payload()["pairs"]]))
    if args.csv:
        print(f"table: {args.csv}")
    return 0


def cmd_simulate(args) -> int:
    from .experiments.closed_loops import build_for
    from .experiments.simulate import simulate_steps
    from .fileio import atomic_folder, check_folder_name, check_replaceable_dir
    from .report.tables import format_table

    if args.out:
        check_folder_name(args.out, "--out", "DIR/<diagram>/ with the diagram, its step responses and their CSV")
        _check_figures()
    cfg = _scenario(args)
    cd = build_for(cfg, args.diagram, args.plant, source=args.source, alpha=args.alpha and tuple(args.alpha), at=args.at)
    folder = Path(args.out) / cd.name if args.out else None
    if folder is not None:  # before the simulation: a folder of the user's is refused now
        check_replaceable_dir(folder, "--out")
    res = simulate_steps(cd, cfg)
    amp = res.runs[0].amplitude
    alpha = cd.design.alpha
    payload = {"diagram": cd.name, **_used(args.source, cd.model.at, args.plant),
               "alpha": list(alpha) if alpha is not None else None, "step_rad": amp,
               "placement": cd.design.placement, **res.payload()}
    if args.out:
        from .report.plotting import write_diagram_outputs
        from .report.tables import write_steps_csv

        with atomic_folder(folder, "--out") as tmp:  # whole, or the old folder stays; one writer at a time
            written = write_diagram_outputs(cd, res, cfg, tmp)  # graphviz and the step-response figure
            written.append(write_steps_csv(res, tmp / f"{cd.name}_steps.csv"))
        payload["files"] = [str(folder / p.name) for p in written]
    if args.json:
        _json(payload)
        return 0
    print(_used_line(args.source, cd.model.at, args.plant))
    print(f"{cd.name}: alpha {alpha}, step {amp} rad")
    print(PAIR_NOTE)
    print(format_table(["pair", "overshoot %", "settling s", "rise s", "ss error", "peak command N m/rad", "peak applied N m/rad"],
                       [[f"{p['input']}-{p['output']}", p["overshoot_pct"], p["settling_time_s"],
                         p["rise_time_s"] if p["rise_time_s"] is not None else "-", p["steady_state_error"],
                         p["peak_command_Nm_per_rad"], p["peak_applied_Nm_per_rad"]] for p in payload["pairs"]]))
    return 0


def cmd_compare(args) -> int:
    from .design.controller import design_report_controller, luenberger_factor
    from .experiments.compare import compare
    from .model.linearize import linear_model
    from .report.tables import format_table

    from .experiments.closed_loops import check_sections

    cfg = _scenario(args)
    check_sections(cfg, "compare")
    dcfg, simcfg = cfg.design, cfg.simulation
    pp = dcfg.pole_placement
    alpha = tuple(args.alpha) if args.alpha else pp.alpha
    model = linear_model(cfg, args.source, args.at)
    comp = design_report_controller(model, alpha, luenberger_factor(dcfg), pp.allow_unstable)
    res = compare(model, comp, dcfg.estimation_error, max(simcfg.t_final, 8.0), log_period=simcfg.log_period,
                  simulator_config=simcfg.simulator)
    payload = {**res.payload(), **_used(args.source, model.at, "linear")}
    if args.json:
        _json(payload)
        return 0
    print(_used_line(args.source, model.at, "linear"))
    print(format_table(["pair", "SF s", "OBC Eq20 s", "OBC Eq20 + error s", "report code s"],
                       [[f"{p['input']}-{p['output']}", p["sf_settling_time_s"], p["obc_settling_time_s"],
                         p["obc_estimation_error_settling_time_s"], p["obc_report_code_settling_time_s"]]
                        for p in payload["pairs"]]))
    return 0


def cmd_experiment(args) -> int:
    from .experiments.suite import run_experiment
    from .fileio import check_output_dir, check_replaceable_dir
    from .report.tables import to_json

    exp = experiment(args.name)  # a registered one (a plugin's too): one line otherwise, before any work
    if args.out:
        check_output_dir(args.out, "--out")
        check_replaceable_dir(Path(args.out) / args.name, "--out")
        _check_figures()
    # the executor runs an experiment's independent work: its designs, the digital sweep's runs, the workspace
    # map's cells, the tracking samples
    parallel = exp.executor and (not exp.samples or args.samples is not None)
    for option, given in (("--workers", args.workers is not None), ("--scheduler", args.scheduler is not None)):
        if given and not parallel:
            takers = [n for n in experiment_names() if experiment(n).executor and not experiment(n).samples]
            raise ConfigError(f"{option}: runs the independent work of {', '.join(takers)} and tracking --samples; "
                              f"expected no {option} with {args.name}" + (" without --samples" if exp.samples
                                                                          else ""))
    if args.samples is not None and not exp.samples:
        raise ConfigError(f"--samples: the tracking experiment's runs on perturbed arms; expected no --samples "
                          f"with {args.name}")
    if args.samples is not None:
        from .config.schema import check_sweep_samples

        check_sweep_samples(args.samples, "--samples")
    context = _executor_context(args) if parallel else None
    cfg = _scenario(args)
    progress = not args.json  # a bar on stderr, on a terminal only; stdout stays the JSON alone
    import contextlib

    with context if context is not None else contextlib.nullcontext() as executor:
        result = run_experiment(args.name, cfg, args.plant, executor=executor, samples=args.samples,
                                progress=progress)
        if args.out:  # the figures drawn side by side on the same workers
            from .report.experiments import write_experiment

            write_experiment(result, cfg, Path(args.out), executor=executor)
    if args.json:
        print(to_json(result.payload))
        return 0
    from .report.experiments import experiment_text
    from .report.tables import terminal_width

    print(experiment_text(result.payload, terminal_width()))
    return 0


def _executor_options(args):
    """Check ``--scheduler`` and ``--workers``: (a Dask executor context whose scheduler answered, or None;
    the local workers; a note on them). Before any work: a bad or silent scheduler costs only its probe."""
    from .experiments.parallel import DaskExecutor, check_workers

    if args.scheduler is not None and not args.scheduler.strip():
        raise ConfigError("--scheduler: expected a Dask scheduler address (tcp://host:8786), got an empty one")
    if args.scheduler and args.workers is not None:
        raise ConfigError("--workers: the Dask scheduler's workers do the work; expected --workers or --scheduler")
    workers, note = check_workers(args.workers)
    dask = None
    if args.scheduler:
        dask = DaskExecutor(args.scheduler)
        dask.check()
    return dask, workers, note


def _executor_context(args):
    """The executor ``--scheduler`` or ``--workers`` ask for, as a context manager: a Dask client, a process
    pool, or inline for one worker."""
    from .experiments.parallel import default_executor

    dask, workers, note = _executor_options(args)
    if note:
        print(f"arm-drake: {note}", file=sys.stderr)
    return dask if dask is not None else default_executor(workers)


def cmd_robustness(args) -> int:
    from .experiments.parallel import default_executor
    from .experiments.robustness import (
        evaluate_sample,
        make_job,
        parameter_names,
        run_sweep,
        summarize,
    )
    from .experiments.robustness import check_sweep_folder
    from .fileio import writer_lock
    from .report.robustness import robustness_table, write_robustness
    from .report.tables import format_table, to_json

    if args.out:
        check_sweep_folder(args.out, "--out")
        _check_figures()
    if args.samples is not None:
        from .config.schema import check_sweep_samples

        check_sweep_samples(args.samples, "--samples")
    if args.sample is not None and args.sample < 0:
        raise ConfigError(f"--sample: expected a sample index >= 0, got {args.sample}")
    if args.sample is not None:
        for option, given in (("--samples", args.samples is not None), ("--out", args.out is not None),
                              ("--scheduler", args.scheduler is not None), ("--workers", args.workers is not None)):
            if given:
                raise ConfigError(f"{option}: a sweep's option; --sample K reruns one sample in this process "
                                  "(expected --sample alone)")
    # the address first: a bad or silent scheduler costs nothing but its probe
    context, workers, note = _executor_options(args)
    cfg = _scenario(args)
    rb = cfg.robustness
    if args.samples is not None:
        rb.samples = args.samples
    if args.seed is not None:
        if not 0 <= args.seed < 2**32:
            raise ConfigError(f"--seed: expected an integer 0 <= seed < 2^32, got {args.seed}")
        rb.seed = args.seed
    job = make_job(cfg)
    if args.sample is not None:
        # one sample alone, as the sweep computed it (sample k depends on (seed, k) only)
        rec = evaluate_sample(job, args.sample)
        import math

        from .experiments.metrics import PAIRS

        def finite(v):  # an unsettled pair (inf) or a diverged or invalid run (inf, nan) has no number
            return float(v) if math.isfinite(v) else None

        payload = {"k": args.sample, "seed": rb.seed, "valid": bool(rec["valid"]), "reason": rec["reason"],
                   "parameters": dict(zip(parameter_names(), rec["factors"].ravel().tolist())),
                   "designs": [{"name": name, "diverged": bool(rec["diverged"][d]),
                                "pairs": [{"input": i, "output": j, "overshoot_pct": finite(rec["overshoot"][d, p]),
                                           "settled": bool(math.isfinite(rec["settling"][d, p])),
                                           "settling_time_s": finite(rec["settling"][d, p]),
                                           "steady_state_error": finite(rec["sse"][d, p])}
                                          for p, (i, j) in enumerate(PAIRS)],
                                "peak_torque_Nm": rec["peak_u"][d].tolist()}
                               for d, (name, _) in enumerate(job.designs)]}
        if args.json:
            print(to_json(payload))
            return 0
        print(f"sample {args.sample} (seed {rb.seed}): parameters / nominal")
        print(format_table(["parameter", "value / nominal"], list(payload["parameters"].items())))
        for des in payload["designs"]:
            print(f"{des['name']}:")
            print(format_table(["pair", "overshoot %", "settling s", "ss error"],
                               [[f"{p['input']}-{p['output']}", "-" if p["overshoot_pct"] is None else p["overshoot_pct"],
                                 p["settling_time_s"] if p["settled"] else "not settled",
                                 "-" if p["steady_state_error"] is None else p["steady_state_error"]]
                                for p in des["pairs"]]))
        return 0
    if note:
        print(f"arm-drake: {note}", file=sys.stderr)
    if context is None:
        context = default_executor(min(workers, -(-rb.samples // rb.block)))
    import contextlib

    # the folder's lock from the start to the summary: a second run on it is refused before it computes
    with writer_lock(Path(args.out) / "blocks") if args.out else contextlib.nullcontext():
        with context as executor:
            sweep = run_sweep(job, rb.samples, block=rb.block, executor=executor, out_dir=args.out,
                              progress=not (args.no_progress or args.json))
        payload = summarize(sweep)
        if args.out:
            write_robustness(sweep, payload, Path(args.out))
    if args.json:
        print(to_json(payload))
        return 0
    print(_used_line(payload["model"]["source"], payload["model"]["at"], payload["plant"]) +
          " (each sample's arm; the designs made on the nominal one's model)")
    print(f"robustness: {payload['samples']} samples (seed {payload['seed']}, {payload['n_valid']} valid, "
          f"{sweep.computed} computed, {sweep.reused} reused), spreads {payload['uncertainty']}")
    if payload["truncated"]:
        print(f"truncated to physical values: {payload['truncated']}")
    print(format_table(*robustness_table(payload)))
    return 0


def cmd_animate(args) -> int:
    from .experiments.animation import GENERATOR, record_animation
    from .fileio import check_folder_name, check_owned_file, owned_file, write_text_atomic

    import math

    for option in ("amplitude", "duration", "torque"):
        value = getattr(args, option)
        if value is not None and not math.isfinite(value):
            raise ConfigError(f"--{option}: expected a finite number, got {value}")
    if args.experiment != "step":
        what = ("holds the arm at rest" if args.experiment == "disturbance" else
                "follows the scenario's trajectory")
        for option in ("input", "amplitude"):
            if getattr(args, option) is not None:
                raise ConfigError(f"--{option}: sets the reference step; the {args.experiment} animation {what} "
                                  "(expected it with --experiment step only)")
    out = Path(args.out)
    if out.suffix.lower() in (".html", ".htm") and not out.is_dir():
        page = out  # --out page.html: exactly that file
    else:
        check_folder_name(out, "--out", f"animation_{args.experiment}.html")
        page = out / f"animation_{args.experiment}.html"
    check_owned_file(page, "--out", GENERATOR.encode())  # a page of the user's is refused before the run
    cfg = _scenario(args)
    torque = args.torque
    if torque is None and args.experiment == "disturbance":
        torque = ANIMATION_TORQUE_NM
    if args.experiment == "disturbance" and args.duration is not None and args.duration <= cfg.disturbance.start_s:
        raise ConfigError(f"--duration: ends before the disturbance starts (disturbance.start_s = "
                          f"{cfg.disturbance.start_s} s); expected more than that, got {args.duration}")
    anim = record_animation(cfg, args.experiment, 1 if args.input is None else args.input,
                            0.3 if args.amplitude is None else args.amplitude, duration=args.duration,
                            torque_Nm=torque, design=args.design)
    with owned_file(page, "--out", GENERATOR.encode()) as real:  # one writer; a killed run's leftovers removed
        write_text_atomic(real, anim.html)
    print(f"wrote {page} ({anim.frames} frames; open it in a browser, no server needed)")
    return 0


def cmd_excite(args) -> int:
    import numpy as np

    from .experiments.identification import log_text, run_excitation
    from .fileio import check_output_dir, write_text_atomic

    check_output_dir(args.out, "--out")
    cfg = _scenario(args)
    log = run_excitation(cfg)  # it refuses a section it does not apply, and an arm it cannot fit, before the run
    path = write_text_atomic(Path(args.out) / "excitation.csv", log_text(log))
    ident = cfg.identification
    print(f"wrote {path}: {log.t.size} samples over {log.t[-1]:g} s, every {ident.sample_period_s:g} s")
    print(f"motion: {ident.harmonics} harmonics of {ident.base_frequency_hz:g} Hz about operating_point.q, the best "
          f"of {ident.candidates} candidates (seed {ident.seed}); regressor condition number {log.condition_number:.4g}")
    print(f"tracked by {ident.design}; noise {ident.measurement_noise_std_rad:g} rad on the angles, "
          f"{ident.torque_noise_std_Nm:g} N m on the torques")
    print(f"peak |u| per joint [N m]: {', '.join(f'{v:.4g}' for v in np.max(np.abs(log.u), axis=1))}")
    return 0


def cmd_identify(args) -> int:
    import numpy as np

    from .experiments.identification import arm_yaml, identified_arm, identify, read_log
    from .fileio import check_output_file, write_text_atomic
    from .report.tables import format_table

    if args.write_scenario:
        check_output_file(args.write_scenario, "--write-scenario")
    cfg = _scenario(args)
    log = read_log(args.data, "--data")
    res = identify(log, cfg)
    res = {"data": str(args.data), **res}
    if args.write_scenario:
        arm, residual = identified_arm(res, cfg)
        write_text_atomic(args.write_scenario, "# the arm identified by arm-drake identify from "
                          f"{args.data}: use it with --config\n" + arm_yaml(arm))
        res["written_scenario"] = {"path": str(args.write_scenario),
                                   "base_parameter_residual": residual.tolist()}
    if args.json:
        _json(res)
        return 0
    print(f"identified from {args.data}: {res['fit']['rows']} rows (filter {res['fit']['filter_window_samples']} "
          f"samples, condition number {res['fit']['condition_number']:.4g})")
    print(format_table(["base parameter", "estimate", "std error"],
                       [[b["name"], b["estimate"], b["std_error"]] for b in res["base_parameters"]]))
    print()
    print(format_table(["joint", "viscous N m s/rad", "std error", "Coulomb N m", "std error"],
                       [[f["joint"], f["viscous_Nm_s_per_rad"], f["viscous_std_error"], f["coulomb_Nm"],
                         f["coulomb_std_error"]] for f in res["friction"]]))
    print()
    print(f"M(q0) [kg m^2]: {np.round(res['mass_matrix_at_q0'], 6).tolist()}")
    print(f"g(q0) [N m]: {np.round(res['gravity_at_q0_Nm'], 6).tolist()}")
    rms = res["validation"]["torque_rms_error_Nm"]
    print(f"held-out torque rms error [N m]: {', '.join(f'{v:.3g}' for v in rms)} "
          f"({res['validation']['samples']} samples)")
    if args.write_scenario:
        worst = max(abs(v) for v in res["written_scenario"]["base_parameter_residual"])
        print(f"wrote {args.write_scenario}: a physical arm with these base parameters (largest miss {worst:.3g}: "
              "the link axes hold the centres of mass)")
    return 0


def cmd_reproduce(args) -> int:
    from .fileio import check_replaceable_dir
    from .report.reproduce import reproduce

    from .experiments.parallel import check_workers, default_executor

    check_replaceable_dir(args.out, "--out")
    _check_figures()
    workers, note = check_workers(args.workers)
    if note:
        print(f"arm-drake: {note}", file=sys.stderr)
    with default_executor(workers) as executor:
        reproduce(args.config, Path(args.out), progress=not args.quiet, scenario_name=args.scenario,
                  overrides=args.set, allow_large=args.allow_large, executor=executor)
    return 0


def cmd_scenarios(args) -> int:
    from .config.load import scenario_descriptions

    described = scenario_descriptions(args.config)
    width = max(len(n) for n in described)
    print("\n".join(f"{name:{width}s}  {text}".rstrip() for name, text in described.items()))
    return 0


def script_parser(doc: str) -> argparse.ArgumentParser:
    """The argument parser of a script in ``diagrams/``: ``--out`` and the scenario options.

    Parameters
    ----------
    doc : str
        The script's docstring; its first line is the description, the rest the epilog.

    Returns
    -------
    argparse.ArgumentParser
        With ``--out DIR`` (default ``./out``), ``--config``, ``--scenario``,
        ``--set``; :func:`scenario_of` turns its result into a Scenario.

    Examples
    --------
    >>> import arm_drake as ad
    >>> args = ad.script_parser("A script.").parse_args(["--out", "here", "--scenario", "Lqr"])
    >>> args.out, ad.scenario_of(args).name
    ('here', 'Lqr')
    """
    first, _, rest = (doc or "").strip().partition("\n")
    parser = OneLineParser(description=first, epilog=rest.strip() or None,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out", metavar="DIR", help="output folder (default ./out)")
    _common(parser)
    return parser


def scenario_of(args):
    """The scenario a :func:`script_parser` (or CLI) result names: ``--config``, ``--scenario``, ``--set``."""
    return _scenario(args)


def run_script(main) -> None:
    """Run a script's ``main()`` the way the CLI runs a command, then exit.

    An :class:`~arm_drake.errors.ArmDrakeError` is one line on stderr and exit
    status 2; Ctrl-C is one line and 130; otherwise ``main()``'s return value
    (0 by default) is the exit status.
    """
    prog = Path(sys.argv[0]).name
    try:
        status = int(main() or 0)
    except ArmDrakeError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        status = 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        status = 130
    sys.exit(status)


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="arm-drake",
        description="Model, linearize and control a geared 3-DOF planar arm with Drake.",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"arm-drake {__version__}")
    parser.add_argument("--plugin", metavar="MODULE", action="append", default=[],
                        help="import MODULE first: its controller kinds are then known to every command "
                             "(repeatable; installed packages' entry points of the group arm_drake.plugins "
                             "load too)")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("model", help="print the linear model, its operating point and analysis")
    _common(p)
    _source(p)
    p.add_argument("--at", choices=POINTS, default="report",
                   help="report: the configured point and torques (tau = 0, not an equilibrium, default); "
                        "equilibrium: the same q0 with u0 = g(q0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--versus", choices=SOURCES, help="compare the dynamic blocks with another source")
    p.add_argument("--markdown", action="store_true", help="with --versus: a Markdown table")
    p.set_defaults(func=cmd_model)

    p = sub.add_parser("search", help="the report's alpha search over the pole pattern")
    _common(p)
    _source(p, "eq15")
    p.add_argument("--at", choices=POINTS, default="report",
                   help="report: the configured point and torques (tau = 0, not an equilibrium, default); "
                        "equilibrium: the same q0 with u0 = g(q0)")
    p.add_argument("--csv", metavar="FILE", help="write the full table here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--slow", action="store_true", help="the straightforward per-combination loop (reference)")
    p.add_argument("--placement", choices=("robust", "decoupling"),
                   help="override search.placement: robust (Tits-Yang, the report's) or decoupling")
    p.add_argument("--workers", type=int, default=None, help="processes for the fast search (default: all cores)")
    p.add_argument("--allow-large", action="store_true",
                   help="run a grid of more than 1,000,000 combinations (refused otherwise)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    p.set_defaults(func=cmd_search)

    p = sub.add_parser("simulate", help="simulate one controller diagram (3 step runs) and print its metrics")
    _common(p)
    _source(p)
    p.add_argument("--at", choices=POINTS, default=None,
                   help="default: report for the linear plant (the report's point), equilibrium for the "
                        "nonlinear one (the arm is held only where gravity is compensated)")
    p.add_argument("--diagram", choices=("sf", "obc"), default="sf", help="state feedback or observer-based")
    p.add_argument("--plant", choices=("linear", "nonlinear"), default="linear",
                   help="linear: the linear model as the plant (default, the report's own setting; unit steps, "
                        "as the report's); nonlinear: Drake's MultibodyPlant of the URDF (steps of "
                        "simulation.nonlinear_step, small enough for the linear design to hold; the "
                        "experiments' default)")
    p.add_argument("--alpha", type=float, nargs=3, metavar="A", help="override the pole-placement alpha")
    p.add_argument("--out", metavar="DIR",
                   help="also write DIR/<diagram>.dot (.svg with graphviz), the step responses as "
                        "<diagram>_steps.csv and <diagram>_steps.png/.svg")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("compare", help="state feedback vs observer-based compensator (Fig5), 4 variants")
    _common(p)
    _source(p, "eq15")
    p.add_argument("--at", choices=POINTS, default="report",
                   help="report: the configured point and torques (tau = 0, not an equilibrium, default); "
                        "equilibrium: the same q0 with u0 = g(q0)")
    p.add_argument("--alpha", type=float, nargs=3, metavar="A", help="override the pole-placement alpha")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("reproduce", help="reproduce the report into a folder (report.md, results.json)")
    _common(p)
    p.add_argument("--out", default="arm_drake_report", help="output folder (default ./arm_drake_report)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--allow-large", action="store_true",
                   help="run a search grid of more than 1,000,000 combinations (refused otherwise)")
    p.add_argument("--workers", type=int, default=None,
                   help="local processes for the experiments' independent parts (default: all cores)")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("experiment", help="run an experiment beyond the report (each design side by side)")
    p.add_argument("name", metavar="NAME",
                   help="; ".join(f"{e}: {experiment(e).summary}" for e in experiment_names()))
    _common(p)
    p.add_argument("--plant", choices=("linear", "nonlinear"), default="nonlinear",
                   help="nonlinear: Drake's MultibodyPlant of the URDF, designs at the gravity-compensated "
                        "equilibrium (default: the experiments ask how the design does on the real arm, where "
                        "simulate defaults to the report's linear plant); linear: the linear model at the "
                        "scenario's point")
    p.add_argument("--out", metavar="DIR",
                   help="also write DIR/<name>/ (results.json, report.md, figures; whole or not at all)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    p.add_argument("--samples", type=int, metavar="N",
                   help="tracking: also run every design on N arms of robustness.uncertainty (seed robustness.seed)")
    p.add_argument("--workers", type=int, default=None,
                   help="margins, compare-designs, torque-limits, digital, workspace, tracking --samples: local "
                        "processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="the experiments --workers names: a Dask scheduler (tcp://host:8786) to run on "
                        "(pip install 'arm_drake[distributed]')")
    p.set_defaults(func=cmd_experiment)

    p = sub.add_parser("robustness", help="Monte Carlo over parameter errors: nominal designs on perturbed arms")
    _common(p)
    p.add_argument("--samples", type=int, help="perturbed arms (default robustness.samples)")
    p.add_argument("--seed", type=int, help="sample k is drawn from (seed, k) alone (default robustness.seed)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="a Dask scheduler (tcp://host:8786) to run the samples on (pip install 'arm_drake[distributed]')")
    p.add_argument("--sample", type=int, metavar="K", help="rerun sample K alone and print it")
    p.add_argument("--out", metavar="DIR",
                   help="keep the samples in DIR/blocks (a rerun resumes) and write DIR/summary/ (results, figures)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    p.set_defaults(func=cmd_robustness)

    p = sub.add_parser("animate", help="record a Meshcat animation of the nonlinear arm as one standalone HTML file")
    _common(p)
    p.add_argument("--experiment", choices=("step", "disturbance", "tracking"), default="step",
                   help="a reference step (default), the scenario's disturbance on the loop at rest, or the "
                        "tracking experiment's large motion with the tool's desired path drawn")
    p.add_argument("--design", metavar="KIND", default=None,
                   help="a registered controller kind (computed_torque, gain_scheduled, ...) instead of the "
                        "scenario's controller")
    p.add_argument("--input", type=int, default=None, help="the joint the step commands (1, 2 or 3; default 1)")
    p.add_argument("--amplitude", type=float, default=None, help="step size [rad] (default 0.3)")
    p.add_argument("--duration", type=float, default=None,
                   help="simulated time [s] (default simulation.t_final; tracking: the trajectory and its hold)")
    p.add_argument("--torque", type=float, default=None, metavar="NM",
                   help=f"with --experiment disturbance: its size [N m] (default {ANIMATION_TORQUE_NM:g}: the "
                        "scenario's 1 N m moves the stiff arm by 0.6 degrees, too little to see)")
    p.add_argument("--out", metavar="DIR", required=True, help="writes DIR/animation_<experiment>.html")
    p.set_defaults(func=cmd_animate)

    p = sub.add_parser("excite", help="run the arm along an exciting motion and log it for identify")
    _common(p)
    p.add_argument("--out", metavar="DIR", required=True,
                   help="writes DIR/excitation.csv: t, q1..q3 [rad], qdot1..qdot3 [rad/s], u1..u3 [N m]")
    p.set_defaults(func=cmd_excite)

    p = sub.add_parser("identify", help="fit the arm's base inertial parameters and friction to a log")
    _common(p)
    p.add_argument("--data", metavar="CSV", required=True, help="a log with the columns excite writes")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--write-scenario", metavar="FILE",
                   help="write a scenario file whose arm has the identified parameters (use it with --config)")
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("scenarios", help="list the named scenarios (packaged, or of --config), one line each")
    p.add_argument("--config", metavar="FILE", help="a file of named scenarios")
    p.set_defaults(func=cmd_scenarios)
    return parser


def _silence_stdout() -> None:
    """Point stdout at /dev/null: what is still buffered for it cannot fail again at exit."""
    import os

    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def _load_plugins(modules) -> None:
    """The user's kinds: ``--plugin`` modules and the installed entry points (only where there are any, so a
    plain run imports no Drake system for them)."""
    from importlib.metadata import entry_points

    from .config.design import PLUGIN_GROUP

    if modules or entry_points(group=PLUGIN_GROUP):
        from .systems.kinds import load_plugins

        load_plugins(modules)


def main(argv: list[str] | None = None) -> int:
    """Run one command; every error a user can provoke is one line on stderr.

    Exit status: 0 done, 2 a domain error (bad input, a design or simulation
    that cannot be done), 130 interrupted (SIGINT, Ctrl-C), 143 terminated
    (SIGTERM). Interrupted runs leave earlier output files as they were.
    """
    import logging

    parser = build_parser()
    args = parser.parse_args(argv)
    # the library's notes (a long search's estimate) go to stderr, one line each
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("arm-drake: %(message)s"))
    root = logging.getLogger("arm_drake")
    root.addHandler(handler)
    root.setLevel(logging.INFO)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    # Python's own SIGINT handler, unless the shell that started us ignores SIGINT (a background job)
    previous_int = (signal.signal(signal.SIGINT, _on_sigint)
                    if signal.getsignal(signal.SIGINT) is signal.default_int_handler else None)
    STOP["asked"] = None
    try:
        _load_plugins(args.plugin)
        if hasattr(args, "set"):  # a command of a scenario: refused here if bad, before the command's imports
            _scenario(args)
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a refused write of the output surfaces here, inside the one-line handling
        return status
    except ArmDrakeError as exc:
        print(f"arm-drake: error: {exc}", file=sys.stderr)
        return 2
    except Terminated:
        print("arm-drake: terminated (SIGTERM); earlier outputs are unchanged", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("arm-drake: interrupted; earlier outputs are unchanged", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (``| head``): nothing more to say, and nothing to say it to
        _silence_stdout()
        return 0
    except OSError as exc:
        import errno

        if exc.errno not in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO):
            raise
        # stdout refused its bytes (``> /dev/full``, a full disk behind a redirection); files go through
        # fileio, whose errors are OutputErrors above
        _silence_stdout()
        print(f"arm-drake: error: stdout: cannot write the output ({exc.strerror}); expected room for it on the "
              "disk it is redirected to", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
        if previous_int is not None:
            signal.signal(signal.SIGINT, previous_int)
        STOP["asked"] = None
        root.removeHandler(handler)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
