"""``arm-drake excite`` and ``arm-drake identify``: log the arm along an exciting motion, fit the arm to a log."""

from __future__ import annotations

from pathlib import Path

from .base import Command, json_option, out_option, print_result, scenario, scenario_options

#: What ``excite --out DIR`` writes: the log ``identify --data`` reads.
WRITES = ("DIR/excitation.csv",)
#: The first line of a scenario ``identify --write-scenario`` writes (only such a file is replaced).
SCENARIO_SIGNATURE = "# the arm identified by arm-drake identify"


def excite_arguments(p) -> None:
    scenario_options(p)
    out_option(p, WRITES, note="its columns t, q1..q3 [rad], qdot1..qdot3 [rad/s], u1..u3 [N m]", required=True)


def excite(args) -> int:
    from ..experiments.identification import LOG_SIGNATURE, log_text, run_excitation
    from ..fileio import check_folder_name, check_owned_file, owned_file, write_text_atomic
    from ..report.text import excitation_text

    check_folder_name(args.out, "--out", "excitation.csv")  # --out x.csv is a file's name, not a folder's
    target = Path(args.out) / "excitation.csv"
    check_owned_file(target, "--out", LOG_SIGNATURE.encode())  # a user's excitation.csv is refused before the run
    cfg = scenario(args)
    log = run_excitation(cfg)  # it refuses a section it does not apply, and an arm it cannot fit, before the run
    with owned_file(target, "--out", LOG_SIGNATURE.encode()) as real:  # one writer; a killed run's leftovers go
        write_text_atomic(real, log_text(log))
    print(excitation_text(log, cfg.identification, target))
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
    from ..errors import ConfigError
    from ..fileio import check_owned_file, owned_file, write_text_atomic
    from ..report.text import identification_text

    if args.write_scenario:
        if Path(args.write_scenario).resolve() == Path(args.data).resolve():
            raise ConfigError(f"--write-scenario: {args.write_scenario} is the log --data reads; expected another "
                              "file for the scenario")
        # a file of the user's is refused before the fit; only a scenario identify wrote is replaced
        check_owned_file(args.write_scenario, "--write-scenario", SCENARIO_SIGNATURE.encode())
    cfg = scenario(args)
    res = {"data": str(args.data), **fit(read_log(args.data, "--data"), cfg)}
    if args.write_scenario:
        arm, residual = identified_arm(res, cfg)
        with owned_file(args.write_scenario, "--write-scenario", SCENARIO_SIGNATURE.encode()) as real:
            write_text_atomic(real, f"{SCENARIO_SIGNATURE} from {args.data}: use it with --config\n" + arm_yaml(arm))
        res["written_scenario"] = {"path": str(args.write_scenario), "base_parameter_residual": residual.tolist()}
    return print_result(args, res, lambda: identification_text(res))


EXCITE = Command(name="excite", help="run the arm along an exciting motion and log it for identify",
                 arguments=excite_arguments, run=excite, writes=WRITES)
IDENTIFY = Command(name="identify", help="fit the arm's base inertial parameters and friction to a log",
                   arguments=identify_arguments, run=identify)
