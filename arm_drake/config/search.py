"""The ``search`` section: the report's alpha grid and its spec, with their validation.
"""

from dataclasses import dataclass

from ..errors import ConfigError
from .arm import three
from .checks import check_positive, colon_range, colon_range_size


@dataclass(kw_only=True)
class Search:
    """The report's alpha search.

    Attributes
    ----------
    alpha1, alpha2, alpha3 : list [start, stop, step]
        MATLAB-style ranges [1/s] (the report's 3:0.1:5, 6:0.1:8, 6:0.1:8).
    max_overshoot_pct : float
        Spec on overshoot [%] (5); > 0.
    max_settling_time_s : float
        Spec on the 2 % settling time [s] (3); > 0.
    max_final_error_pct : float
        A pair that settles farther than this % of its step from its target is reported as settled off
        target (2; > 0): the settling band is about where the response ends, which friction or a play can
        leave short of the target.
    placement : str
        ``robust`` (the report's: Tits-Yang, as python-control's ``place``) or
        ``decoupling`` (each pole pair on its own joint, closed form: see
        :mod:`arm_drake.design.decoupling`).
    """

    alpha1: list[float] = three(3.0, 5.0, 0.1)
    alpha2: list[float] = three(6.0, 8.0, 0.1)
    alpha3: list[float] = three(6.0, 8.0, 0.1)
    max_overshoot_pct: float = 5.0
    max_settling_time_s: float = 3.0
    max_final_error_pct: float = 2.0
    placement: str = "robust"

    def grids(self):
        """The three alpha grids (numpy arrays), validated."""
        return tuple(colon_range(*getattr(self, f"alpha{k}"), f"search.alpha{k}") for k in (1, 2, 3))

    def grid_sizes(self) -> tuple[int, int, int]:
        """How many values each grid has, validated, without making them."""
        return tuple(colon_range_size(*getattr(self, f"alpha{k}"), f"search.alpha{k}") for k in (1, 2, 3))


#: Pole placements of the search.
SEARCH_PLACEMENTS = ("robust", "decoupling")


def validate_search(sr: Search) -> None:
    """Check the ``search`` section."""
    for k in (1, 2, 3):
        name = f"search.alpha{k}"
        v = getattr(sr, name.split(".")[1])
        if len(v) != 3:
            raise ConfigError(f"{name}: expected [start, stop, step], got {v!r}")
    sr.grid_sizes()  # finite, ordered, a step > 0: checked without making the grids
    for k in (1, 2, 3):
        start = round(getattr(sr, f"alpha{k}")[0], 12)
        if start <= 0:
            raise ConfigError(
                f"search.alpha{k}: expected a range of alphas > 0 (poles in the left half-plane), starts at {start:g}"
            )
    check_positive(sr.max_overshoot_pct, "search.max_overshoot_pct")
    check_positive(sr.max_settling_time_s, "search.max_settling_time_s")
    check_positive(sr.max_final_error_pct, "search.max_final_error_pct")
    if sr.placement not in SEARCH_PLACEMENTS:
        raise ConfigError(f"search.placement: expected one of {', '.join(SEARCH_PLACEMENTS)}, "
                          f"got {sr.placement!r}")
