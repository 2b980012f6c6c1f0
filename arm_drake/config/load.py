"""Loading scenarios by the rules of Drake's ``yaml_load_typed``, with dotted paths in every message.

As in Drake's ``examples/hardware_sim``: the schema's defaults, then a file
(optionally one named scenario of it, ``child_name``), then a YAML text
override (``--set``), each merged over the previous; unknown keys are rejected.

The raw YAML is first checked against the schema by :func:`check_against_schema`,
which walks the dataclass fields (no field list is repeated here) and names the
dotted path of a bad value (``yaml_load_typed``'s own messages do not say where it
sits), then merged by :func:`merge_typed`, which follows ``yaml_load_typed``'s
rules without importing Drake (a test loads every packaged scenario both ways).
"""

from __future__ import annotations

import copy
import dataclasses
import re
import types
import typing
from importlib import resources
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

from ..fileio import read_regular_file

from ..errors import ConfigError
from .design import known_tags, load_registered_kinds
from .schema import Scenario, normalize

#: The packaged file of named scenarios.
SCENARIOS_FILE = "data/scenarios.yaml"
#: Bounds on what a configuration may be: bytes of a file, values after aliases are expanded, nesting depth
#: (a scenario is five levels deep; a file beyond these is an accident or an attack, not a scenario).
MAX_CONFIG_BYTES = 1 << 20
MAX_VALUES = 100_000
MAX_DEPTH = 32


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats (``5e-5``, ``1e6``) and tags kept.

    PyYAML follows YAML 1.1, where ``5e-5`` (no dot) is a string; Drake's
    loader and every user read it as a number.
    """


_FLOAT = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$")
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


class _Tagged(dict):
    """A mapping that carried a ``!Tag`` in the YAML."""

    tag = ""


def _construct_tagged(loader, suffix, node):
    out = _Tagged(loader.construct_mapping(node, deep=True) if isinstance(node, yaml.MappingNode) else {})
    out.tag = suffix
    if not isinstance(node, yaml.MappingNode):
        # a kind's fields come as a mapping; a scalar or list payload would silently mean the defaults
        kind = "a list" if isinstance(node, yaml.SequenceNode) else f"a scalar {node.value!r}"
        out.payload_error = f"{kind} (line {node.start_mark.line + 1})"
    return out


_LEADING_ZERO = re.compile(r"^[-+]?0[0-9_]+$")


def _construct_int(loader, node):
    # YAML 1.1 reads 0100 as octal 64 and 1:30 as 90 (sexagesimal); YAML 1.2, and every user, would not
    value = loader.construct_scalar(node)
    if _LEADING_ZERO.match(value) or ":" in value or "_" in value:
        raise _BadNumber(value, node.start_mark)
    return yaml.SafeLoader.construct_yaml_int(loader, node)


class _BadNumber(Exception):
    def __init__(self, value, mark):
        super().__init__(value)
        self.value, self.mark = value, mark


_Loader.add_multi_constructor("!", _construct_tagged)
_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


class _DuplicateKey(Exception):
    def __init__(self, key, mark):
        super().__init__(key)
        self.key, self.mark = key, mark


def _construct_mapping_once(loader, node, deep=False):
    # PyYAML lets the last of two equal keys win in silence; a typo'd copy of a
    # section would then replace the real one without a word
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in seen:
            raise _DuplicateKey(key, key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_Loader.construct_mapping = _construct_mapping_once


def parse_yaml(text: str, origin: str) -> dict:
    """Parse YAML text to a mapping (tags kept), or raise a one-line ConfigError."""
    try:
        data = yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except RecursionError:
        raise ConfigError(f"{origin}: nested too deeply to read; expected a scenario a few levels deep") from None
    except _BadNumber as exc:
        raise ConfigError(
            f"{origin}: line {exc.mark.line + 1}: {exc.value!r} is a YAML 1.1 octal or sexagesimal number; "
            "expected a plain decimal number (no leading zeros, no ':' or '_')"
        ) from None
    except _DuplicateKey as exc:
        raise ConfigError(
            f"{origin}: line {exc.mark.line + 1}: duplicate key {exc.key!r}; expected each key once "
            "(the last one would silently win)"
        ) from None
    except yaml.YAMLError as exc:
        where = ""
        mark = getattr(exc, "problem_mark", None)
        if mark is not None:
            where = f" at line {mark.line + 1}, column {mark.column + 1}"
        raise ConfigError(f"{origin}: not valid YAML{where} ({getattr(exc, 'problem', None) or exc})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        hint = _colon_hint(data)
        raise ConfigError(f"{origin}: expected a mapping at the top level, got {type(data).__name__}{hint}")
    _check_size(data, origin)
    return data


def _check_size(data, origin: str) -> None:
    """At most :data:`MAX_VALUES` values (aliases counted each time they are used) nested at most :data:`MAX_DEPTH`."""
    count, stack = 0, [(data, 1)]
    while stack:  # iterative: a deep or self-multiplying file must not recurse or run for long
        value, depth = stack.pop()
        count += 1
        if count > MAX_VALUES:
            raise ConfigError(f"{origin}: holds (or its aliases expand to) more than {MAX_VALUES} values; "
                              "expected a scenario of a few hundred")
        if depth > MAX_DEPTH:
            raise ConfigError(f"{origin}: nested more than {MAX_DEPTH} levels deep; expected a scenario a few "
                              "levels deep")
        if isinstance(value, dict):
            stack.extend((v, depth + 1) for v in value.values())
            stack.extend((k, depth + 1) for k in value)
        elif isinstance(value, list):
            stack.extend((v, depth + 1) for v in value)


def _colon_hint(value) -> str:
    """A hint for ``arm:{gravity:1.62}``: YAML reads a colon with no space after it as part of a string."""
    if isinstance(value, str) and re.search(r":[^ ]", value):
        return " (YAML needs a space after each colon: 'arm: {gravity: 1.62}')"
    return ""


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def check_against_schema(value: Any, schema: Any, path: str) -> None:
    """Check raw YAML ``value`` against the type ``schema``; raise ConfigError naming ``path``.

    Handles the types the schema uses: dataclasses, ``Union`` of dataclasses
    (tagged), ``Optional``, ``list[float]``, ``float``, ``bool``, ``str``.
    """
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    # ``Optional[float]`` and ``float | None`` are two spellings of one union (the second was not checked here:
    # a quoted number reached Drake's loader, which read "  1_0 " as 10 or named its own classes)
    if origin is typing.Union or origin is types.UnionType:
        options = [a for a in args if a is not type(None)]
        if value is None and type(None) in args:
            return
        if len(options) == 1:
            return check_against_schema(value, options[0], path)
        names = [o.__name__ for o in options]
        tag = getattr(value, "tag", None)
        if getattr(value, "payload_error", None):
            raise ConfigError(f"{path}: !{tag} takes a mapping of its fields (e.g. !{tag} {{}}), "
                              f"got {value.payload_error}")
        if tag is None:
            tag = names[0]  # untagged means the union's first kind, as in yaml_load_typed
        if tag not in names:
            raise ConfigError(f"{path}: unknown kind !{tag}; expected one of {', '.join('!' + n for n in names)}")
        return check_against_schema(value, options[names.index(tag)], path)
    if origin is list:
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list of numbers, got {type(value).__name__} {value!r}")
        for i, v in enumerate(value):
            check_against_schema(v, args[0], f"{path}[{i}]")
        return
    if dataclasses.is_dataclass(schema):
        if not isinstance(value, Mapping):
            hint = _colon_hint(value)
            raise ConfigError(f"{path or 'the top level'}: expected a mapping, got {type(value).__name__} "
                              f"{value!r}{hint}")
        hints = typing.get_type_hints(schema)
        fields = {f.name: hints[f.name] for f in dataclasses.fields(schema) if f.name != "name"}
        for key, v in value.items():
            if not isinstance(key, str):
                raise ConfigError(f"{path or 'the top level'}: keys are field names; expected a string, "
                                  f"got {type(key).__name__} {key!r}")
            if key not in fields:
                raise ConfigError(f"{_join(path, str(key))}: unknown key; expected one of {', '.join(fields)}"
                                  f"{_colon_hint(key)}")
            check_against_schema(v, fields[key], _join(path, key))
        return
    if schema is float:
        if not _is_number(value):
            raise ConfigError(f"{path}: expected a number, got {type(value).__name__} {value!r}")
        return
    if schema is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ConfigError(f"{path}: expected a whole number, got {type(value).__name__} {value!r}")
        return
    if schema is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return
    if schema is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {type(value).__name__} {value!r}")
        return


class _Dumper(yaml.SafeDumper):
    """Writes checked data back as YAML text for Drake's loader, tags included."""


_Dumper.add_representer(_Tagged, lambda d, v: d.represent_mapping("!" + v.tag, dict(v)))


#: Keys of earlier files and where they moved: (section, old key, new mapping, new key).
LEGACY_KEYS = (("design", "alpha", "controller", "alpha"), ("design", "allow_unstable", "controller", "allow_unstable"),
               ("design", "observer_factor", "observer", "factor"), ("simulation", "accuracy", "simulator", "accuracy"))


def _check_legacy_keys(data: dict) -> None:
    """An earlier file's key beside its new place, or where it cannot apply, is refused instead of resolved in silence."""
    for section, old, new, key in LEGACY_KEYS:
        part = data.get(section)
        if not isinstance(part, Mapping) or old not in part:
            continue
        target = part.get(new)
        if isinstance(target, Mapping) and key in target:
            raise ConfigError(f"{section}.{old}: an earlier name of {section}.{new}.{key}; expected one of them, "
                              "got both")
        if old == "observer_factor" and getattr(target, "tag", "") == "Kalman":
            raise ConfigError(f"{section}.{old}: sets the Luenberger observer's factor; the scenario's observer is "
                              "!Kalman")


#: Keys of one section that say the same thing two ways: (section, key, other key).
EXCLUSIVE_KEYS = (("trajectory", "end_effector_targets_m", "waypoints_rad"),)


def _check_exclusive_keys(data: dict) -> None:
    """Two keys of one mapping that would each set the motion: refused (the targets replaced the waypoints in
    silence)."""
    for section, key, other in EXCLUSIVE_KEYS:
        part = data.get(section)
        if isinstance(part, Mapping) and part.get(key) is not None and part.get(other) is not None:
            raise ConfigError(f"{section}.{key}: given beside {section}.{other}; expected one of them (the "
                              f"{key} would replace the {other})")


def _load_typed(data: dict, defaults: Scenario) -> Scenario:
    """``data`` (checked) merged over ``defaults``: a new scenario, ``defaults`` untouched."""
    if _tags(data) - known_tags():  # a tag of no registered kind: an installed plugin's, perhaps
        load_registered_kinds()
    check_against_schema(data, Scenario, "")
    _check_legacy_keys(data)
    _check_exclusive_keys(data)
    return merge_typed(data, Scenario, defaults)


def merge_typed(value: Any, schema: Any, current: Any) -> Any:
    """Raw YAML ``value`` (checked by :func:`check_against_schema`) merged over ``current`` of type ``schema``.

    Written here, not Drake's ``yaml_load_typed``, because importing Drake costs more than the rest of the
    loading together and the configuration is the leaf every command starts from; it follows
    ``yaml_load_typed``'s rules (with its defaults: ``retain_map_defaults``, keys absent keep their values),
    which a test checks on every packaged scenario and on overrides of every kind of field:

    * a mapping merges into the dataclass it sets, key by key;
    * a list replaces the list (its items from their defaults);
    * ``Optional[X]``: null sets None; a value merges into the current X, or a new one;
    * a tagged union: the tag (untagged: the first kind) chooses the type; a value of another type is
      replaced by that type's defaults before the merge;
    * an int into a float field becomes a float.
    """
    origin, args = typing.get_origin(schema), typing.get_args(schema)
    if origin is typing.Union or origin is types.UnionType:
        if value is None:
            return None
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            base = current if current is not None else options[0]()
            return merge_typed(value, options[0], base)
        tag = getattr(value, "tag", None) or options[0].__name__
        chosen = next(o for o in options if o.__name__ == tag)
        return merge_typed(value, chosen, current if isinstance(current, chosen) else chosen())
    if origin is list:
        item = args[0]
        return [merge_typed(v, item, _fresh(item)) for v in value]
    if dataclasses.is_dataclass(schema):
        new = copy.deepcopy(current)
        hints = typing.get_type_hints(schema)
        for key, v in value.items():
            setattr(new, key, merge_typed(v, hints[key], getattr(new, key)))
        return new
    if schema is float and type(value) is int:
        return float(value)
    return value


def _tags(value: Any) -> set:
    """The ``!Tags`` anywhere in raw YAML ``value``."""
    found, stack = set(), [value]
    while stack:
        v = stack.pop()
        if isinstance(v, _Tagged):
            found.add(v.tag)
        if isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, list):
            stack.extend(v)
    return found


def _fresh(schema: Any) -> Any:
    """A list item's starting value, as ``yaml_load_typed`` makes it: None for a union, else the default."""
    origin = typing.get_origin(schema)
    if origin is typing.Union or origin is types.UnionType:
        return None
    return (origin or schema)()


def _read(path: Path) -> str:
    # bounded, a regular file only: /dev/zero, a FIFO with no writer or a huge file is refused, not read
    raw = read_regular_file(path, MAX_CONFIG_BYTES, str(path), "a YAML configuration of a few kilobytes",
                            show_path=False)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {exc.start}); expected a YAML configuration") from None


def scenarios_text() -> str:
    """The packaged named scenarios (``arm_drake/config/data/scenarios.yaml``)."""
    return resources.files("arm_drake.config").joinpath(SCENARIOS_FILE).read_text(encoding="utf-8")


def scenario_names(filename: str | Path | None = None) -> list[str]:
    """Names of the scenarios in ``filename`` (default: the packaged file)."""
    text = scenarios_text() if filename is None else _read(Path(filename))
    return list(parse_yaml(text, str(filename or "scenarios.yaml")))


def scenario_descriptions(filename: str | Path | None = None) -> dict[str, str]:
    """Each scenario of ``filename`` (default: the packaged file) with its description.

    The description is the comment block right above the scenario's name in the
    file, joined on one line ("" where there is none).

    Examples
    --------
    >>> import arm_drake as ad
    >>> ad.scenario_descriptions()["Moon"]
    'The same arm on the Moon.'
    """
    text = scenarios_text() if filename is None else _read(Path(filename))
    names = scenario_names(filename)
    out, comment = {}, []
    for line in text.splitlines():
        if line.startswith("#"):
            comment.append(line.lstrip("#").strip())
            continue
        key = line.split(":", 1)[0].strip() if line[:1] not in (" ", "\t", "") and ":" in line else None
        if key in names and key not in out:
            out[key] = " ".join(comment)
        comment = [] if line.strip() == "" or key is not None else comment
    return {n: out.get(n, "") for n in names}


def load_scenario(filename: str | Path | None = None, scenario_name: str | None = None,
                  text: str | Sequence[str] | None = None) -> Scenario:
    """Load a scenario: defaults, then a file or one named scenario, then a YAML override.

    Parameters
    ----------
    filename : path, optional
        A YAML file.  Without ``scenario_name`` it is one scenario (today's
        configuration files); with it, a mapping of named scenarios.
    scenario_name : str, optional
        A scenario of ``filename``, or of the packaged ``scenarios.yaml`` when
        no file is given.
    text : str or sequence of str, optional
        YAML merged last, each in turn (``--set 'arm: {gravity: 1.62}'``, repeatable).

    Returns
    -------
    Scenario
        Validated (:func:`~arm_drake.config.schema.validate`).

    Raises
    ------
    ConfigError
        A one-line message naming the file or field and what was expected.

    Examples
    --------
    >>> import arm_drake as ad
    >>> ad.load_scenario(scenario_name="Moon").arm.gravity
    1.62
    >>> ad.load_scenario(text="arm: {gravity: 1.62}").arm.gravity
    1.62
    """
    scenario = Scenario()
    name = "default"
    if filename is not None or scenario_name is not None:
        origin = str(filename) if filename is not None else "scenarios.yaml"
        data = parse_yaml(scenarios_text() if filename is None else _read(Path(filename)), origin)
        if scenario_name is not None:
            if scenario_name not in data:
                raise ConfigError(
                    f"scenario: no scenario {scenario_name!r} in {origin}; expected one of {', '.join(map(str, data))}"
                )
            data = data[scenario_name]
            if data is None:
                data = {}
            if not isinstance(data, dict):
                raise ConfigError(f"{scenario_name}: expected a mapping, got {type(data).__name__}")
            name = f"{origin}:{scenario_name}" if filename is not None else scenario_name
        else:
            name = origin
        scenario = _load_typed(data, scenario)
    # one --set after another: a later one overrides an earlier one key by key
    for override in ([text] if isinstance(text, str) else list(text or [])):
        if override:
            scenario = _load_typed(parse_yaml(override, "--set"), scenario)
            if not name.endswith(" + --set"):
                name += " + --set"
    scenario.name = name
    return normalize(scenario)


def scenario_from_mapping(data: Mapping[str, Any]) -> Scenario:
    """A scenario from a Python mapping merged over the defaults (tests and scripts)."""
    return load_scenario(text=yaml.safe_dump(dict(data)) if data else None)


def default_scenario() -> Scenario:
    """The report's Eq14 scenario."""
    return load_scenario()
