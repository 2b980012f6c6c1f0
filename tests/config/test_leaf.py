"""The configuration is the leaf layer: it loads and refuses scenarios without Drake, knows the built-in kinds
statically, and merges YAML exactly as Drake's ``yaml_load_typed`` does."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from arm_drake.config import load_scenario, scenario_names
from arm_drake.config.load import check_against_schema, parse_yaml, scenarios_text
from arm_drake.config.schema import Scenario, normalize
from arm_drake.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]


def _run(code: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=kw.pop("cwd", ROOT),
                          **kw)


def test_loading_and_refusing_scenarios_imports_neither_drake_nor_matplotlib():
    code = ("import sys\n"
            "from arm_drake.config import load_scenario, scenario_names\n"
            "from arm_drake.errors import ConfigError\n"
            "for n in scenario_names(): load_scenario(scenario_name=n)\n"
            "for bad in ('arm: {gravty: 1}', 'arm: {gravity: -1}', 'design: {controller: !Nope {}}'):\n"
            "    try: load_scenario(text=bad)\n"
            "    except ConfigError as e: print('refused', str(e).split(':')[0])\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'pydrake', 'matplotlib', 'control', 'scipy'}))\n")
    r = _run(code, check=True)
    assert r.stdout.split("\n") == ["refused arm.gravty", "refused arm.gravity", "refused design.controller",
                                    "[]", ""], r.stdout


def test_every_packaged_scenario_loads_from_a_source_tree_without_an_install():
    """With no installed metadata at all (``PYTHONPATH`` on a checkout), the built-in kinds' tags still load:
    the configuration knows them itself, and the entry points add only users' kinds."""
    code = ("import importlib.metadata as md\n"
            "md.entry_points = lambda **kw: []  # nothing installed\n"
            "from arm_drake.config import load_scenario, scenario_names\n"
            "kinds = sorted({type(load_scenario(scenario_name=n).design.controller).__name__ for n in scenario_names()})\n"
            "print(' '.join(kinds))\n")
    r = _run(code, check=True, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    # the packaged scenarios use these tags (scenarios.yaml): a kind left out of the static table would fail
    used = sorted({t for n, v in parse_yaml(scenarios_text(), "scenarios.yaml").items() for t in _tags_in(v)}
                  - {"Luenberger", "Kalman"} | {"PolePlacement"})
    assert r.stdout.split() == used


def _tags_in(value):
    tag = getattr(value, "tag", None)
    if tag:
        yield tag
    for v in (value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()):
        yield from _tags_in(v)


def test_the_package_declares_no_entry_point_for_its_own_kinds():
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert '[project.entry-points."arm_drake.plugins"]' not in text


def test_the_simulator_config_is_drakes_field_for_field():
    from pydrake.systems.analysis import SimulatorConfig as Drake

    from arm_drake.config.simulation import SimulatorConfig

    ours = {f.name: (f.type, getattr(SimulatorConfig(), f.name)) for f in dataclasses.fields(SimulatorConfig)}
    drake = {f.name: (f.type.__name__, getattr(Drake(), f.name)) for f in Drake.__fields__}
    assert {k: (t if isinstance(t, str) else t.__name__, v) for k, (t, v) in ours.items()} == drake


def _drake_load(data: dict, defaults: Scenario) -> Scenario:
    """The same data through Drake's own ``yaml_load_typed`` (the loader's reference)."""
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    from arm_drake.config import load as loader

    loader._check_exclusive_keys(data)
    return yaml_load_typed(schema=Scenario, data=yaml.dump(data, Dumper=loader._Dumper), defaults=defaults)


OVERRIDES = [
    "arm: {gravity: 1, effort_limits: [10, 20, 30]}",  # ints into floats, an Optional list from None
    "design: {controller: !Lqr {R: [1, 1, 1]}}",  # another kind: its defaults, then the field
    "design: {controller: {alpha: [4, 6, 7]}}",  # untagged: the first kind, merged into the current one
    "design: {observer: !Kalman {}}",
    "simulation: {simulator: {integration_scheme: runge_kutta3, accuracy: 1e-6}}",  # a nested struct, merged
    "implementation: {sample_period_s: 0.01, encoder_counts_per_rev: 1024}",
    "arm: {drivetrain: {motor: {current_limit_A: [4, 4, 4]}}}",  # an Optional dataclass from None, merged from its defaults
    "arm: {drivetrain: {coulomb_friction_Nm: [0.1, 0.1, 0.1]}}",
    "trajectory: {end_effector_targets_m: [[0.5, 0.5, 0.0], [0.8, 0.3, 0.0]]}",  # a list of lists
    "arm: {effort_limits: null}",
]


@pytest.mark.parametrize("name", [None, *scenario_names()])
def test_the_loader_merges_as_drakes_yaml_load_typed_on_every_packaged_scenario(name):
    from pydrake.common.yaml import yaml_dump_typed

    from arm_drake.config.load import merge_typed

    data = {} if name is None else (parse_yaml(scenarios_text(), "scenarios.yaml")[name] or {})
    ours = merge_typed(data, Scenario, Scenario())
    theirs = _drake_load(data, Scenario())
    assert ours == theirs
    for text in OVERRIDES:
        over = parse_yaml(text, "--set")
        check_against_schema(over, Scenario, "")  # what the loader checks before it merges
        mine, drake = merge_typed(over, Scenario, ours), _drake_load(over, theirs)
        assert mine == drake, text
        assert yaml_dump_typed(mine) == yaml_dump_typed(drake), text
    assert ours == Scenario() or name is not None  # the merge made a new scenario, the defaults untouched
    assert Scenario() == merge_typed({}, Scenario, Scenario())


def test_an_unknown_tag_is_refused_in_one_line_naming_the_field():
    with pytest.raises(ConfigError, match=r"^design\.controller: unknown kind !Nope; expected one of "
                                          r"!PolePlacement, !Lqr, !Decoupling"):
        load_scenario(text="design: {controller: !Nope {}}")


def test_loading_leaves_the_scenario_it_merges_over_as_it_was():
    base = load_scenario()
    before = dataclasses.replace(base)
    from arm_drake.config.load import merge_typed

    after = normalize(merge_typed(parse_yaml("arm: {gravity: 1.62}", "--set"), Scenario, base))
    assert after.arm.gravity == 1.62 and base.arm.gravity == before.arm.gravity == 9.81
