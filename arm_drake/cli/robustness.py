"""``arm-drake robustness``: Monte Carlo over parameter errors, the nominal designs on perturbed arms."""

from __future__ import annotations

import contextlib
from pathlib import Path

from ..errors import ConfigError
from .base import (
    Command,
    check_figures,
    executor_options,
    json_option,
    note,
    out_option,
    print_result,
    scenario,
    scenario_options,
    scheduler_option,
    workers_option,
)

#: What ``--out DIR`` writes: the sweep's identity and its blocks of samples (kept: a rerun resumes), the summary.
WRITES = ("DIR/run.json (the sweep a rerun must match to resume)", "DIR/blocks/<block>.npz (the samples, kept)",
          "DIR/summary/results.json", "DIR/summary/report.md", "DIR/summary/<design>_<figure>.png",
          "DIR/summary/<design>_<figure>.svg")


def arguments(p) -> None:
    scenario_options(p)
    p.add_argument("--samples", type=int, help="perturbed arms (default robustness.samples)")
    p.add_argument("--seed", type=int, help="sample k is drawn from (seed, k) alone (default robustness.seed)")
    workers_option(p)
    scheduler_option(p, "the samples")
    p.add_argument("--sample", type=int, metavar="K", help="rerun sample K alone and print it")
    out_option(p, WRITES, note="a rerun resumes from the blocks; the summary folder whole or not at all")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    json_option(p)


def _check(args) -> None:
    if args.out:
        from ..experiments.robustness import check_sweep_folder

        check_sweep_folder(args.out, "--out")
        check_figures()
    if args.samples is not None:
        from ..config.schema import check_sweep_samples

        check_sweep_samples(args.samples, "--samples")
    if args.sample is not None and args.sample < 0:
        raise ConfigError(f"--sample: expected a sample index >= 0, got {args.sample}")
    if args.sample is not None:
        for option, given in (("--samples", args.samples is not None), ("--out", args.out is not None),
                              ("--scheduler", args.scheduler is not None), ("--workers", args.workers is not None)):
            if given:
                raise ConfigError(f"{option}: a sweep's option; --sample K reruns one sample in this process "
                                  "(expected --sample alone)")
    if args.seed is not None and not 0 <= args.seed < 2**32:
        raise ConfigError(f"--seed: expected an integer 0 <= seed < 2^32, got {args.seed}")


def run(args) -> int:
    from ..experiments.parallel import default_executor
    from ..experiments.robustness import make_job, run_sweep, sample_payload, summarize
    from ..fileio import writer_lock
    from ..report.robustness import sweep_text, write_robustness
    from ..report.text import sample_text

    _check(args)
    # the address first: a bad or silent scheduler costs nothing but its probe
    context, workers, said = executor_options(args)
    cfg = scenario(args)
    rb = cfg.robustness
    if args.samples is not None:
        rb.samples = args.samples
    if args.seed is not None:
        rb.seed = args.seed
    job = make_job(cfg)
    if args.sample is not None:  # one sample alone, as the sweep computed it (sample k depends on (seed, k) only)
        payload = sample_payload(job, args.sample, rb.seed, max_final_error_pct=cfg.search.max_final_error_pct)
        return print_result(args, payload, lambda: sample_text(payload))
    note(said)
    if context is None:
        context = default_executor(min(workers, -(-rb.samples // rb.block)))
    # the folder's lock from the start to the summary: a second run on it is refused before it computes
    with writer_lock(Path(args.out) / "blocks") if args.out else contextlib.nullcontext():
        with context as executor:
            sweep = run_sweep(job, rb.samples, block=rb.block, executor=executor, out_dir=args.out,
                              progress=not (args.no_progress or args.json))
        payload = summarize(sweep)
        if args.out:
            write_robustness(sweep, payload, Path(args.out))
    return print_result(args, payload, lambda: sweep_text(payload, computed=sweep.computed, reused=sweep.reused))


COMMAND = Command(name="robustness", help="Monte Carlo over parameter errors: nominal designs on perturbed arms",
                  arguments=arguments, run=run, writes=WRITES)
