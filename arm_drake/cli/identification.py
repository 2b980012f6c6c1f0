"""``arm-drake excite`` and ``arm-drake identify``: log the arm along an exciting motion, fit the arm to a log."""

from __future__ import annotations

from pathlib import Path

from .base import Command, json_option, out_option, print_result, scenario, scenario_options

#: What ``excite --out DIR`` writes: the log ``identify --data`` reads.
WRITES = ("DIR/excitation.csv",)


def excite_arguments(p) -> None:
    scenario_options(p)
    out_option(p, WRITES, note="its columns t, q1..q3 [rad], qdot1..qdot3 [rad/s], u1..u3 [N m]", required=True)


def excite(args) -> int:
    from ..experiments.identification import log_text, run_excitation
    from ..fileio import check_output_dir, write_text_atomic
    from ..report.text import excitation_text

    check_output_dir(args.out, "--out")
    cfg = scenario(args)
    log = run_excitation(cfg)  # it refuses a section it does not apply, and an arm it cannot fit, before the run
    path = write_text_atomic(Path(args.out) / "excitation.csv", log_text(log))
    print(excitation_text(log, cfg.identification, path))
    return 0


def identify_arguments(p) -> None:
    scenario_options(p)
    p.add_argument("--data", metavar="CSV", required=True, help="a log with the columns excite writes")
    json_option(p, "print one JSON object")
    p.add_argument("--write-scenario", metavar="FILE",
                   help="write FILE: a scenario whose arm has the identified parameters (use it with --config)")


def identify(args) -> int:
    from ..experiments.identification import arm_yaml, identified_arm, read_log
    from ..experiments.identification import identify as fit
    from ..fileio import check_output_file, write_text_atomic
    from ..report.text import identification_text

    if args.write_scenario:
        check_output_file(args.write_scenario, "--write-scenario")
    cfg = scenario(args)
    res = {"data": str(args.data), **fit(read_log(args.data, "--data"), cfg)}
    if args.write_scenario:
        arm, residual = identified_arm(res, cfg)
        write_text_atomic(args.write_scenario, "# the arm identified by arm-drake identify from "
                          f"{args.data}: use it with --config\n" + arm_yaml(arm))
        res["written_scenario"] = {"path": str(args.write_scenario), "base_parameter_residual": residual.tolist()}
    return print_result(args, res, lambda: identification_text(res))


EXCITE = Command(name="excite", help="run the arm along an exciting motion and log it for identify",
                 arguments=excite_arguments, run=excite, writes=WRITES)
IDENTIFY = Command(name="identify", help="fit the arm's base inertial parameters and friction to a log",
                   arguments=identify_arguments, run=identify)
