"""Output feedback: a state-feedback design plus its observer, and the loop's poles.

The state feedback of each controller kind is designed by its kind
(``arm_drake.systems.kinds``: ``design_controller`` there dispatches on the
scenario's ``design.controller``); this module adds the observer of the
scenario's ``design.observer`` (:func:`observer_gain`: ``!Luenberger`` places
the controller's poles on x times a factor, ``!Kalman`` is Drake's
steady-state Kalman gain for the scenario's noise) and the report's own
design (:func:`design_report_controller`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..config import Design, Kalman, Luenberger
from ..boundary import array, instance
from ..errors import DesignError
from ..model.linearize import LinearModel
from .kalman import filter_riccati_check, kalman_gain, noise_covariances
from .observer import design_observer
from .placement import (
    StateFeedbackDesign,
    design_state_feedback,
    pole_imaginary_parts,
    report_poles,
)


@dataclass(frozen=True)
class ObserverDesign:
    """An observer gain and what it was made from.

    Attributes
    ----------
    L : ndarray (6, 3)
    poles : ndarray of complex
        eig(A - L C).
    kind : str
        ``luenberger`` or ``kalman``.
    entries : dict
        For the JSON (the Kalman filter's ``W`` and ``V``).
    """

    L: np.ndarray
    poles: np.ndarray
    kind: str
    entries: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Compensator:
    """State feedback plus observer: the full output-feedback design.

    Attributes
    ----------
    sf : StateFeedbackDesign
        K, G and the closed-loop poles.
    L : ndarray (6, 3)
        Observer gain.
    observer_poles : ndarray of complex
    observer : ObserverDesign or None
        Where the gain came from (None for :func:`design_report_controller`'s).
    """

    sf: StateFeedbackDesign
    L: np.ndarray
    observer_poles: np.ndarray
    observer: ObserverDesign | None = None


def closed_loop_poles(model, sf: StateFeedbackDesign, L=None) -> np.ndarray:
    """Poles of a loop on its design model: the design's (eig(A - B K); integral action: the augmented
    loop's, as designed), then eig(A - L C) with an observer gain ``L``."""
    instance(model, LinearModel, "closed_loop_poles(model)", "a LinearModel (arm_drake.linear_model)")
    instance(sf, StateFeedbackDesign, "closed_loop_poles(sf)", "a StateFeedbackDesign")
    if L is not None:
        L = array(L, (model.A.shape[0], model.C.shape[0]), "closed_loop_poles(L)", "a finite gain, states x outputs")
    poles = sf.loop_poles(model.A, model.B)
    if L is not None:
        A, C = np.asarray(model.A, dtype=float), np.asarray(model.C, dtype=float)
        poles = np.concatenate([poles, np.linalg.eigvals(A - np.asarray(L, dtype=float) @ C)])
    return poles


def design_report_controller(model, alpha, observer_factor: float = 5.0, allow_unstable: bool = False) -> Compensator:
    """The report's design on ``model``: poles -alpha_k +- j w_k, observer at factor x poles.

    Parameters
    ----------
    model : LinearModel
    alpha : sequence of 3 floats
    observer_factor : float
    allow_unstable : bool
    """
    poles = report_poles(alpha, pole_imaginary_parts(model.A))
    sf = design_state_feedback(model.A, model.B, model.C, poles, allow_unstable=allow_unstable, alpha=alpha)
    obs_poles = observer_factor * np.asarray(sf.poles)
    return Compensator(sf, design_observer(model.A, model.C, obs_poles, allow_unstable), obs_poles)


def _luenberger(model, spec: Luenberger, sf: StateFeedbackDesign, noise, allow_unstable: bool) -> ObserverDesign:
    # the observer estimates x: the controller's poles on x, times the factor
    poles = spec.factor * np.asarray(sf.estimate_poles(model.A, model.B))
    return ObserverDesign(design_observer(model.A, model.C, poles, allow_unstable), poles, "luenberger")


def _kalman(model, spec: Kalman, sf: StateFeedbackDesign, noise, allow_unstable: bool) -> ObserverDesign:
    if noise is None:
        raise DesignError("design.observer: a !Kalman observer needs the scenario's noise intensities")
    L = kalman_gain(model.A, model.B, model.C, process_intensity=noise.process_intensity,
                    measurement_intensity=noise.measurement_intensity)
    W, V = noise_covariances(model.B, noise.process_intensity, noise.measurement_intensity)
    poles = np.linalg.eigvals(np.asarray(model.A) - L @ np.asarray(model.C))
    return ObserverDesign(L, poles, "kalman", {"W": W, "V": V, **filter_riccati_check(model.A, model.C, W, V, L=L)})


#: Observer kinds: schema class -> gain function.
OBSERVER_GAINS = {Luenberger: _luenberger, Kalman: _kalman}


def observer_gain(model, observer, sf: StateFeedbackDesign, *, noise=None, allow_unstable: bool = False) -> ObserverDesign:
    """The observer ``observer`` (a ``Luenberger`` or ``Kalman`` spec) for the state feedback ``sf``.

    Parameters
    ----------
    model : LinearModel
    observer : Luenberger or Kalman
    sf : StateFeedbackDesign
        A Luenberger observer scales its poles on x (``sf.estimate_poles``).
    noise : Noise, optional
        Required by ``Kalman``: its intensities are the filter's W and V.
    allow_unstable : bool
        Accept observer poles with positive real part.

    Raises
    ------
    DesignError
        When the model or the poles do not admit the gain.

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> kalman = ad.observer_gain(model, ad.Kalman(), sf, noise=s.noise)
    >>> kalman.kind, kalman.L.shape, bool(all(kalman.poles.real < 0))
    ('kalman', (6, 3), True)
    """
    gain = OBSERVER_GAINS.get(type(observer))
    if gain is None:
        raise DesignError(f"design.observer: unknown kind {type(observer).__name__}; expected "
                          f"{' or '.join('!' + c.__name__ for c in OBSERVER_GAINS)}")
    return gain(model, observer, sf, noise, allow_unstable)


def luenberger_factor(design: Design) -> float:
    """The Luenberger observer's factor; the report's 5 under a ``!Kalman`` observer (whose gain replaces it)."""
    return getattr(design.observer, "factor", Luenberger().factor)
