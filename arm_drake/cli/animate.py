"""``arm-drake animate``: a Meshcat recording of the nonlinear arm as one standalone HTML page."""

from __future__ import annotations

import math
from pathlib import Path

from ..config.constants import ANIMATIONS
from ..errors import ConfigError
from .base import Command, out_option, scenario, scenario_options

#: The disturbance ``animate`` shows by default [N m] (the experiment's 1 N m is invisible on screen).
ANIMATION_TORQUE_NM = 10.0
#: What ``--out`` writes: one standalone page.
WRITES = ("DIR/animation_<experiment>.html",)


def arguments(p) -> None:
    scenario_options(p)
    p.add_argument("--experiment", choices=ANIMATIONS, default="step",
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
    out_option(p, WRITES, note="or exactly the page --out PAGE.html", required=True)


def run(args) -> int:
    from ..experiments.animation import GENERATOR, record_animation
    from ..fileio import check_folder_name, check_owned_file, owned_file, write_text_atomic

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
    cfg = scenario(args)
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


COMMAND = Command(name="animate", help="record a Meshcat animation of the nonlinear arm as one standalone HTML file",
                  arguments=arguments, run=run, writes=WRITES)
