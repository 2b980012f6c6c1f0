"""The remedies for the arm as it is: friction compensation and a disturbance observer (options of the
``design`` section around any kind), and the ``drivetrain_experiment``'s remedy designs, with their validation.

Where the encoders sit is ``implementation.encoders`` (:mod:`.implementation`).
"""

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..errors import ConfigError
from ..fileio import read_regular_file
from .checks import check_finite, check_list, check_positive
from .constants import NUM_JOINTS
from .drivetrain import DEFAULT_STICTION_VELOCITY, check_drivetrain_value

#: What drives a friction compensation's velocity (``velocity``).
FRICTION_VELOCITIES = ("measured", "reference", "blend")
#: The largest factor a friction model may be scaled by (a sweep of a wrong model stays a friction model).
MAX_FRICTION_SCALE = 10.0
#: The narrowest smooth sign a compensation may use [rad/s]: narrower makes the law a relay the integrator
#: steps through at its smallest step, and measured-velocity compensation chatter.
MIN_SIGN_WIDTH = 1e-4
#: The widest disturbance-observer bandwidth [Hz]: beyond it the observer is stiffer than the arm's
#: fastest dynamics the runs resolve.
MAX_OBSERVER_BANDWIDTH_HZ = 1000.0
#: The largest identification file a friction compensation reads [bytes] (``identify --json`` is a few kB).
MAX_IDENTIFICATION_BYTES = 1_000_000


@dataclass(kw_only=True)
class FrictionCompensation:
    """A feedforward torque that cancels the drivetrain's friction, added to any kind's command.

    ``tau_ff = scale (b v + F_c tanh(v / sign_width))`` per joint, with ``v`` the velocity named by
    ``velocity``:

    - ``measured`` (the default): the velocity the law acts on (measured, or its estimate). It is the one
      that knows where a joint moves when the reference stands still, as in every step of the report; its
      chatter about rest (on a sampled or noisy velocity) is what a wider ``sign_width_rad_per_s`` trades
      against the friction it leaves uncancelled at low speed.
    - ``reference``: the reference's velocity (a trajectory's q_d'). Noise-free, but nothing while the
      reference stands still: a step gets no compensation.
    - ``blend``: ``s v_ref + (1 - s) v`` with ``s = tanh((v_ref / sign_width)^2)``: the reference's
      velocity while it moves, the measured one at rest.

    The model is the arm's own ``arm.drivetrain`` values (the default), the fields below, or the friction
    of an ``identify --json`` file.

    Attributes
    ----------
    viscous_Nm_s_per_rad, coulomb_Nm : list of 3 float, optional
        The model's viscous [N m s/rad] and Coulomb [N m] friction (>= 0), both or neither; null: the
        arm's ``arm.drivetrain`` (or ``identification``).
    identification : str, optional
        An ``identify --json`` output: its ``friction`` estimates are the model (negative ones as 0).
    sign_width_rad_per_s : float, optional
        The smooth sign's width [rad/s] (>= 1e-4); null: the model's own, ``arm.drivetrain``'s
        ``stiction_velocity_rad_per_s`` (with the fields or an identification, the drivetrain's default
        1e-3 rad/s).
    scale : float
        The model's over- (> 1) or under-estimate (< 1) (0 to 10): what a wrong model costs.
    velocity : str
        ``measured``, ``reference`` or ``blend``.
    """

    viscous_Nm_s_per_rad: Optional[list[float]] = None
    coulomb_Nm: Optional[list[float]] = None
    identification: Optional[str] = None
    sign_width_rad_per_s: Optional[float] = None
    scale: float = 1.0
    velocity: str = "measured"

    def validate(self, path: str) -> None:
        """Check the values; ConfigError naming ``path.<field>``."""
        if (self.viscous_Nm_s_per_rad is None) != (self.coulomb_Nm is None):
            raise ConfigError(f"{path}.coulomb_Nm: the model's viscous and Coulomb friction are set together; "
                              "expected both lists or neither (the arm's own drivetrain)")
        if self.coulomb_Nm is not None:
            if self.identification is not None:
                raise ConfigError(f"{path}.identification: the model is the fields or an identification, not "
                                  "both; expected identification: null")
            for name, bound in (("viscous_Nm_s_per_rad", "viscous_friction_Nm_s_per_rad"),
                                ("coulomb_Nm", "coulomb_friction_Nm")):
                for i, v in enumerate(check_list(getattr(self, name), NUM_JOINTS, f"{path}.{name}")):
                    if v < 0:
                        raise ConfigError(f"{path}.{name}[{i}]: expected a friction >= 0, got {v}")
                    check_drivetrain_value(bound, v, f"{path}.{name}[{i}]")  # the drivetrain's own bounds
        if self.identification is not None:
            identified_friction(self.identification, f"{path}.identification")
        if self.sign_width_rad_per_s is not None:
            w = check_finite(self.sign_width_rad_per_s, f"{path}.sign_width_rad_per_s")
            if not MIN_SIGN_WIDTH <= w <= 10.0:
                raise ConfigError(f"{path}.sign_width_rad_per_s: expected a width >= {MIN_SIGN_WIDTH:g} and <= 10 "
                                  f"rad/s (or null: the drivetrain's own), got {w}")
        s = check_finite(self.scale, f"{path}.scale")
        if not 0.0 <= s <= MAX_FRICTION_SCALE:
            raise ConfigError(f"{path}.scale: expected a factor from 0 to {MAX_FRICTION_SCALE:g}, got {s}")
        if self.velocity not in FRICTION_VELOCITIES:
            raise ConfigError(f"{path}.velocity: expected one of {', '.join(FRICTION_VELOCITIES)}, got "
                              f"{self.velocity!r}")

    def model(self, drivetrain) -> tuple[list[float], list[float], list[float]]:
        """(viscous [N m s/rad], Coulomb [N m], sign widths [rad/s]) per joint, before ``scale``: the fields,
        the identification's, or ``drivetrain``'s (an :class:`~arm_drake.config.drivetrain.Drivetrain`)."""
        own = self.coulomb_Nm is None and self.identification is None
        if self.sign_width_rad_per_s is not None:
            widths = [float(self.sign_width_rad_per_s)] * NUM_JOINTS
        else:
            widths = ([float(v) for v in drivetrain.stiction_velocity_rad_per_s] if own and drivetrain is not None
                      else [DEFAULT_STICTION_VELOCITY] * NUM_JOINTS)
        if self.coulomb_Nm is not None:
            return [float(v) for v in self.viscous_Nm_s_per_rad], [float(v) for v in self.coulomb_Nm], widths
        if self.identification is not None:
            return (*identified_friction(self.identification, "identification"), widths)
        return ([float(v) for v in drivetrain.viscous_friction_Nm_s_per_rad],
                [float(v) for v in drivetrain.coulomb_friction_Nm], widths)


#: Files already read, by (path, modification time, size): validation and every loop built read the model,
#: so a drivetrain experiment's units need not read and parse the file again each.
_IDENTIFIED: dict = {}


def identified_friction(filename: str, name: str) -> tuple[list[float], list[float]]:
    """(viscous, Coulomb) per joint from an ``identify --json`` file, negative estimates as 0 (read once per
    version of the file in a process).

    Raises
    ------
    ConfigError
        Naming ``name`` for a file that cannot be read or is not ``identify``'s output.
    """
    path = Path(filename)
    try:
        info = path.stat()
        key = (str(path.resolve()), info.st_mtime_ns, info.st_size)
    except OSError:
        key = None  # read_regular_file says what is wrong
    if key in _IDENTIFIED:
        viscous, coulomb = _IDENTIFIED[key]
        return list(viscous), list(coulomb)
    out = _read_identified_friction(path, name)
    if key is not None:
        _IDENTIFIED[key] = out
    return list(out[0]), list(out[1])


def _read_identified_friction(path: Path, name: str) -> tuple[list[float], list[float]]:
    filename = str(path)
    raw = read_regular_file(path, MAX_IDENTIFICATION_BYTES, name, "the output of identify --json")
    try:
        data = json.loads(raw.decode("utf-8"))
        rows = data["friction"]
        by_joint = {int(r["joint"]): (float(r["viscous_Nm_s_per_rad"]), float(r["coulomb_Nm"])) for r in rows}
        values = [by_joint[j + 1] for j in range(NUM_JOINTS)]
    except (UnicodeDecodeError, ValueError, KeyError, TypeError, AttributeError):
        raise ConfigError(f"{name}: {filename!r} is not the output of identify --json (expected a 'friction' list "
                          "with viscous_Nm_s_per_rad and coulomb_Nm of joints 1 to 3)") from None
    for j, (b, fc) in enumerate(values):
        if not (math.isfinite(b) and math.isfinite(fc)) or max(abs(b), abs(fc)) > 1e3:
            raise ConfigError(f"{name}: joint {j + 1}'s friction in {filename!r} is not finite or beyond 1000; "
                              "expected a fit identify wrote")
    return [max(0.0, b) for b, _ in values], [max(0.0, fc) for _, fc in values]


@dataclass(kw_only=True)
class DisturbanceObserver:
    """An extended-state observer of a lumped input disturbance d (friction, gravity error, load), which the
    law cancels: u = law(x_hat) - d_hat.

    On the design model with d' = 0 (``x' = A x + B (u + d)``, ``y = C x``) a Luenberger observer of
    [x; d] from the measured angles: the state part's poles at ``state_factor`` x the design's loop poles
    (the report's observer), the disturbance's three at -2 pi ``bandwidth_hz`` x (1, 1.1, 1.2).

    Attributes
    ----------
    bandwidth_hz : float
        How fast d_hat follows d [Hz] (> 0, at most 1000).
    state_factor : float
        The state part's poles over the design's (> 0).
    """

    bandwidth_hz: float = 2.0
    state_factor: float = 5.0

    def validate(self, path: str) -> None:
        """Check the values; ConfigError naming ``path.<field>``."""
        check_positive(self.bandwidth_hz, f"{path}.bandwidth_hz", "a bandwidth [Hz]")
        if self.bandwidth_hz > MAX_OBSERVER_BANDWIDTH_HZ:
            raise ConfigError(f"{path}.bandwidth_hz: expected at most {MAX_OBSERVER_BANDWIDTH_HZ:g} Hz, got "
                              f"{self.bandwidth_hz}")
        check_positive(self.state_factor, f"{path}.state_factor", "a factor")

    def disturbance_poles(self) -> list[float]:
        """The observer's three disturbance poles [1/s]."""
        w = 2.0 * math.pi * float(self.bandwidth_hz)
        return [-w, -1.1 * w, -1.2 * w]


#: What a remedy design is made on (``Remedy.design_model``), and the kinds that design on the drivetrain's.
DESIGN_MODELS = ("rigid", "drivetrain")
DRIVETRAIN_MODEL_KINDS = ("pole_placement", "lqr")
#: Where the encoders sit, as a remedy's name says it.
ENCODER_NAMES = {"motor": None, "link": "link_encoders", "both": "dual_encoders"}


@dataclass(kw_only=True)
class Remedy:
    """A design of the drivetrain experiment with remedies: a registered kind with friction compensation, a
    disturbance observer and the encoders' side, in any combination.

    Attributes
    ----------
    kind : str
        A registered controller kind (designed as the experiment's other designs).
    friction_compensation : FrictionCompensation, optional
        Its model the case's drivetrain (the friction the arm has), unless it has its own.
    disturbance_observer : DisturbanceObserver, optional
    encoders : str
        ``motor``, ``link`` or ``both`` (dual encoders).
    design_model : str
        ``rigid`` (the report's model, as every design) or ``drivetrain``: pole placement or LQR on the
        elastic arm's own 12-state linearization (Drake's ``Linearize`` of the plant the loop runs: the
        springs and viscous friction), with an observer of the 12 states from the encoders' angles (the
        motors', the links' or both). On rigid joints there are no springs: the rigid model.
    spring_damping : float
        With ``design_model: drivetrain`` and pole placement: the damping ratio the three spring modes are
        placed at, their frequencies kept (0 to 1; the default adds a little to the springs' none).
    """

    kind: str = "pole_placement"
    friction_compensation: Optional[FrictionCompensation] = None
    disturbance_observer: Optional[DisturbanceObserver] = None
    encoders: str = "motor"
    design_model: str = "rigid"
    spring_damping: float = 0.02

    @property
    def name(self) -> str:
        """``kind+friction_compensation+disturbance_observer+dual_encoders`` (the remedies it has)."""
        parts = [self.kind, "friction_compensation" if self.friction_compensation is not None else None,
                 "disturbance_observer" if self.disturbance_observer is not None else None,
                 ENCODER_NAMES.get(self.encoders),
                 "drivetrain_model" if self.design_model == "drivetrain" else None]
        return "+".join(p for p in parts if p)

    def options(self) -> dict:
        """The keywords of ``MakeClosedLoopDiagram`` it sets (and, for a design on the drivetrain's model,
        ``design_model`` and ``spring_damping``, which the drivetrain experiment reads)."""
        out = {"friction_compensation": self.friction_compensation,
               "disturbance_observer": self.disturbance_observer, "encoders": self.encoders}
        if self.design_model == "drivetrain":
            out.update(design_model="drivetrain", spring_damping=self.spring_damping)
        return out

    def validate(self, path: str) -> None:
        """Check the remedies; ConfigError naming ``path.<field>``."""
        if self.friction_compensation is not None:
            self.friction_compensation.validate(f"{path}.friction_compensation")
        if self.disturbance_observer is not None:
            self.disturbance_observer.validate(f"{path}.disturbance_observer")
        if self.encoders not in ENCODER_NAMES:
            raise ConfigError(f"{path}.encoders: expected one of {', '.join(ENCODER_NAMES)}, got {self.encoders!r}")
        if self.design_model not in DESIGN_MODELS:
            raise ConfigError(f"{path}.design_model: expected one of {', '.join(DESIGN_MODELS)}, got "
                              f"{self.design_model!r}")
        if self.design_model == "drivetrain":
            if self.kind not in DRIVETRAIN_MODEL_KINDS:
                raise ConfigError(f"{path}.kind: the kinds that design on the drivetrain's model are "
                                  f"{', '.join(DRIVETRAIN_MODEL_KINDS)}; got {self.kind!r}")
            if self.friction_compensation is not None or self.disturbance_observer is not None:
                raise ConfigError(f"{path}.design_model: a design on the drivetrain's model has its own observer "
                                  "and no feedforward; expected no friction_compensation nor disturbance_observer")
        d = check_finite(self.spring_damping, f"{path}.spring_damping")
        if not 0.0 < d <= 1.0:
            raise ConfigError(f"{path}.spring_damping: expected a damping ratio > 0 and <= 1, got {d}")
        if self.name == self.kind:
            raise ConfigError(f"{path}: expected at least one remedy (friction_compensation, disturbance_observer, "
                              f"encoders: link or both); the kind {self.kind!r} alone is drivetrain_experiment.designs'")


def default_remedies() -> list:
    """Each remedy on the report's pole placement and on integral action, and the two that combine."""
    fc, dob = FrictionCompensation, DisturbanceObserver
    out = []
    for kind in ("pole_placement", "integral"):
        out += [Remedy(kind=kind, friction_compensation=fc()), Remedy(kind=kind, disturbance_observer=dob()),
                Remedy(kind=kind, encoders="both"), Remedy(kind=kind, encoders="both", friction_compensation=fc())]
    # link encoders need the observer's velocity (the link's own, fed back, excites the spring: the runs
    # diverge), and the two observers' remedies together
    out += [Remedy(encoders="link", disturbance_observer=dob()),
            Remedy(encoders="both", friction_compensation=fc(), disturbance_observer=dob()),
            Remedy(encoders="both", design_model="drivetrain")]
    return out


__all__ = ["DESIGN_MODELS", "DRIVETRAIN_MODEL_KINDS", "DisturbanceObserver", "ENCODER_NAMES", "FRICTION_VELOCITIES", "FrictionCompensation", "Remedy",
           "default_remedies", "identified_friction"]
