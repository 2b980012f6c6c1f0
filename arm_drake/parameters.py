"""Configuration: YAML loaded into frozen, validated dataclasses.

The default configuration (the report's Eq14) ships inside the package as
``arm_drake/data/default.yaml`` and is read through package resources, so the
package works outside a checkout.  A user's file is merged over it section by
section: a key the user gives replaces the default, a key the user misspells is
rejected.

Every rejection raises :class:`arm_drake.errors.ConfigError` whose message starts
with the dotted name of the field and says what was expected.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml

from .errors import ConfigError

ROTOR_MODELS = ("full", "reflected")
NUM_JOINTS = 3


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number(value: Any, name: str) -> float:
    if not _is_number(value):
        raise ConfigError(f"{name}: expected a number, got {type(value).__name__} {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{name}: expected a finite number, got {value!r}")
    return x


def _triple(value: Any, name: str) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)):
        raise ConfigError(
            f"{name}: expected a list of {NUM_JOINTS} numbers, got {type(value).__name__} {value!r}"
        )
    if len(value) != NUM_JOINTS:
        raise ConfigError(
            f"{name}: expected a list of {NUM_JOINTS} numbers (one per joint), got {len(value)}"
        )
    return tuple(_number(v, f"{name}[{i}]") for i, v in enumerate(value))  # type: ignore[return-value]


def _check_keys(data: Any, allowed: tuple[str, ...], section: str) -> Mapping[str, Any]:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{section}: expected a mapping, got {type(data).__name__} {data!r}")
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        where = f"{section}." if section else ""
        raise ConfigError(
            f"{where}{unknown[0]}: unknown key; expected one of {', '.join(allowed)}"
        )
    return data


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of the 3-link arm (index i = joint/link i).

    Attributes
    ----------
    link_lengths : tuple of float
        a_i, joint i to joint i+1 [m]; > 0.
    com_distances : tuple of float
        l_i, joint i to the centre of mass of link i along the link [m]; 0 <= l_i <= a_i.
    link_masses : tuple of float
        m_l,i [kg]; > 0.
    link_inertias : tuple of float
        I_l,i, moment of inertia of link i about its centre of mass, about the
        joint axis [kg m^2]; >= 0.
    motor_masses : tuple of float
        m_m,i, point mass of motor i located at joint i [kg]; > 0.
    rotor_inertias : tuple of float
        I_m,i, rotor moment of inertia about its spin axis [kg m^2]; >= 0.
    gear_ratios : tuple of float
        k_r,i, rotor turns per joint turn [-]; > 0.
    gravity : float
        Magnitude of gravity, acting along -y of the arm plane [m/s^2]; >= 0.
    rotor_model : str
        ``"full"``: the report's J_OM (rotor spins at w_prev + k_r qdot_i);
        ``"reflected"``: Drake's diagonal-only k_r^2 I_m.
    """

    link_lengths: tuple[float, float, float]
    com_distances: tuple[float, float, float]
    link_masses: tuple[float, float, float]
    link_inertias: tuple[float, float, float]
    motor_masses: tuple[float, float, float]
    rotor_inertias: tuple[float, float, float]
    gear_ratios: tuple[float, float, float]
    gravity: float = 9.81
    rotor_model: str = "full"

    FIELDS = (
        "link_lengths",
        "com_distances",
        "link_masses",
        "link_inertias",
        "motor_masses",
        "rotor_inertias",
        "gear_ratios",
        "gravity",
        "rotor_model",
    )

    def __post_init__(self) -> None:
        p = "arm"
        for name in self.FIELDS[:7]:
            object.__setattr__(self, name, _triple(getattr(self, name), f"{p}.{name}"))
        object.__setattr__(self, "gravity", _number(self.gravity, f"{p}.gravity"))
        for i in range(NUM_JOINTS):
            if self.link_lengths[i] <= 0:
                raise ConfigError(
                    f"{p}.link_lengths[{i}]: expected a length > 0 m, got {self.link_lengths[i]}"
                )
            if self.link_masses[i] <= 0:
                raise ConfigError(
                    f"{p}.link_masses[{i}]: expected a mass > 0 kg, got {self.link_masses[i]}"
                )
            if self.motor_masses[i] <= 0:
                raise ConfigError(
                    f"{p}.motor_masses[{i}]: expected a mass > 0 kg, got {self.motor_masses[i]}"
                )
            if not 0.0 <= self.com_distances[i] <= self.link_lengths[i]:
                raise ConfigError(
                    f"{p}.com_distances[{i}]: centre of mass outside its link; expected "
                    f"0 <= l <= a = {self.link_lengths[i]} m, got {self.com_distances[i]}"
                )
            if self.link_inertias[i] < 0:
                raise ConfigError(
                    f"{p}.link_inertias[{i}]: non-physical inertia; expected >= 0 kg m^2, "
                    f"got {self.link_inertias[i]}"
                )
            if self.rotor_inertias[i] < 0:
                raise ConfigError(
                    f"{p}.rotor_inertias[{i}]: non-physical inertia; expected >= 0 kg m^2, "
                    f"got {self.rotor_inertias[i]}"
                )
            if self.gear_ratios[i] <= 0:
                raise ConfigError(
                    f"{p}.gear_ratios[{i}]: expected a gear ratio > 0, got {self.gear_ratios[i]}"
                )
        if self.gravity < 0:
            raise ConfigError(f"{p}.gravity: expected a magnitude >= 0 m/s^2, got {self.gravity}")
        if self.rotor_model not in ROTOR_MODELS:
            raise ConfigError(
                f"{p}.rotor_model: expected one of {', '.join(ROTOR_MODELS)}, got {self.rotor_model!r}"
            )
        if self.rotor_model == "full":
            # The exact rotor representation (seed-review E5) moves (1 - k) I_m of
            # rotor i onto the body that carries motor i.  That body must stay
            # physically valid, so check it here rather than let Drake reject it.
            for i, izz in enumerate(self.link_izz_full()):
                if izz < 0:
                    raise ConfigError(
                        f"{p}.link_inertias[{i}]: with rotor_model full, link {i + 1} carries "
                        f"rotor terms that leave it a non-physical inertia {izz:.6g} kg m^2; "
                        "expected I_l + k_r I_m (own rotor) + (1 - k_r) I_m (next rotor) >= 0"
                    )

    def link_izz_full(self) -> tuple[float, float, float]:
        """Izz of each link body about its centre of mass for the ``full`` rotor model.

        Derivation (seed-review E5): rotor i spins at ``w_prev + k qdot_i``; its
        kinetic energy ``1/2 I_m (w_prev + k qdot_i)^2`` equals
        ``1/2 [k (k - 1) I_m qdot_i^2 + k I_m w_i^2 + (1 - k) I_m w_prev^2]`` with
        ``w_i = w_prev + qdot_i``.  The first term is Drake's reflected inertia
        with rotor inertia ``(1 - 1/k) I_m``, the second is carried by link i,
        the third by the body holding motor i (link i-1; the base for motor 1,
        where ``w_prev = 0`` and the term vanishes).

        Returns
        -------
        tuple of float
            Izz [kg m^2] of links 1..3.
        """
        k, im = self.gear_ratios, self.rotor_inertias
        out = []
        for i in range(NUM_JOINTS):
            izz = self.link_inertias[i] + k[i] * im[i]
            if i + 1 < NUM_JOINTS:
                izz += (1.0 - k[i + 1]) * im[i + 1]
            out.append(izz)
        return tuple(out)  # type: ignore[return-value]

    def with_rotor_model(self, rotor_model: str) -> "ArmParameters":
        """Return a copy with another rotor model."""
        return dataclasses.replace(self, rotor_model=rotor_model)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> "ArmParameters":
        data = _check_keys(data, cls.FIELDS, "arm")
        missing = [f for f in cls.FIELDS[:7] if f not in data]
        if missing:
            raise ConfigError(f"arm.{missing[0]}: missing; expected a list of {NUM_JOINTS} numbers")
        return cls(**dict(data))


@dataclass(frozen=True)
class OperatingPoint:
    """Operating point of a linearization.

    Attributes
    ----------
    q : tuple of float
        Joint angles theta_1..3 [rad] (theta_1 = -pi/2 hangs link 1 straight down).
    tau : tuple of float
        Joint torques [N m] held constant at the point (the report's point uses 0).
    """

    q: tuple[float, float, float]
    tau: tuple[float, float, float] = (0.0, 0.0, 0.0)

    FIELDS = ("q", "tau")

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _triple(self.q, "operating_point.q"))
        object.__setattr__(self, "tau", _triple(self.tau, "operating_point.tau"))

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> "OperatingPoint":
        data = _check_keys(data, cls.FIELDS, "operating_point")
        if "q" not in data:
            raise ConfigError("operating_point.q: missing; expected a list of 3 angles [rad]")
        return cls(**dict(data))


@dataclass(frozen=True)
class Config:
    """The whole configuration.

    Attributes
    ----------
    arm : ArmParameters
    operating_point : OperatingPoint
    extra : dict
        The later stages' sections as given (merged over the defaults).
    source : str
        Where the configuration came from (a path, or ``"default"``).
    design, search, simulation : DesignConfig, SearchConfig, SimulationConfig
        Those sections parsed and validated at load time.
    """

    arm: ArmParameters
    operating_point: OperatingPoint
    extra: Mapping[str, Any] = field(default_factory=dict)
    source: str = "default"
    design: Any = None
    search: Any = None
    simulation: Any = None

    def digest(self) -> str:
        """A stable hash of the model-relevant values (for caches and provenance)."""
        payload = {
            "arm": dataclasses.asdict(self.arm),
            "operating_point": dataclasses.asdict(self.operating_point),
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


# Sections a configuration may hold; later stages register theirs here.
SECTIONS: tuple[str, ...] = ("arm", "operating_point", "design", "search", "simulation")


def default_config_text() -> str:
    """The text of the default configuration shipped with the package."""
    return resources.files("arm_drake").joinpath("data/default.yaml").read_text(encoding="utf-8")


def _parse_yaml(text: str, origin: str) -> dict:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{origin}: not valid YAML ({exc})") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{origin}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def config_from_mapping(user: Mapping[str, Any], source: str = "mapping") -> Config:
    """Build a :class:`Config` from a mapping merged over the defaults.

    Parameters
    ----------
    user : mapping
        Sections to override (``arm``, ``operating_point``, ...); any key given
        replaces the default's key of the same section.
    source : str
        Provenance recorded in the result.

    Raises
    ------
    ConfigError
        For an unknown section or key, a wrong type or a non-physical value.
    """
    _check_keys(user, SECTIONS, "")
    merged = _parse_yaml(default_config_text(), "default.yaml")
    for section, values in user.items():
        if values is None:
            continue
        if not isinstance(values, Mapping):
            raise ConfigError(f"{section}: expected a mapping, got {type(values).__name__} {values!r}")
        base = merged.setdefault(section, {})
        base.update(copy.deepcopy(dict(values)))
    extra = {k: v for k, v in merged.items() if k not in ("arm", "operating_point")}
    design, search, simulation = _parse_sections(extra)
    return Config(
        arm=ArmParameters.from_mapping(merged.get("arm", {})),
        operating_point=OperatingPoint.from_mapping(merged.get("operating_point", {})),
        extra=extra,
        source=source,
        design=design,
        search=search,
        simulation=simulation,
    )


def _parse_sections(extra: Mapping[str, Any]):
    """Parse the ``design``, ``search`` and ``simulation`` sections, rejecting bad ones at load time.

    Their dataclasses live with the stages that use them (imported here, not at
    module level, because those stages import this module).
    """
    from .design import DesignConfig
    from .search import SearchConfig
    from .simulate import SimulationConfig

    return (
        DesignConfig.from_mapping(extra.get("design")),
        SearchConfig.from_mapping(extra.get("search")),
        SimulationConfig.from_mapping(extra.get("simulation")),
    )


def load_config(path: str | Path | None = None) -> Config:
    """Load a configuration file, or the packaged default when ``path`` is None.

    Parameters
    ----------
    path : str or Path, optional
        A YAML file; its sections are merged over the default.

    Returns
    -------
    Config

    Raises
    ------
    ConfigError
        If the file cannot be read, is not YAML, or holds an invalid value.
    """
    if path is None:
        return config_from_mapping({}, source="default")
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read configuration ({exc.strerror})") from None
    return config_from_mapping(_parse_yaml(text, str(p)), source=str(p))


def default_config() -> Config:
    """The report's Eq14 configuration."""
    return load_config(None)
