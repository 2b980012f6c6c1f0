import pytest

from arm_drake.errors import ConfigError
from arm_drake.report.reproduce import reproduce


def test_bad_section_rejected_before_any_work(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("design:\n  observer_factor: -5\n")
    out = tmp_path / "rep"
    with pytest.raises(ConfigError, match=r"design\.observer_factor: expected a factor > 0"):
        reproduce(f, out, progress=False)
    assert not out.exists()


def test_model_section_alone(tmp_path):
    res = reproduce(None, tmp_path, progress=False, sections=("model",))
    assert set(res["models"]) == {"eq15", "symbolic-as-printed", "symbolic", "drake", "drake@equilibrium"}
    assert (tmp_path / "report.md").read_text().startswith("# arm_drake: the report reproduced")
