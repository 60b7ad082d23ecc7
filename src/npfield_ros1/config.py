"""Loading config dataclasses from YAML files or dicts, with validation.

One dataclass per component lives next to the component; this module only turns a
mapping into such a dataclass, recursing into nested dataclass fields, rejecting unknown
keys and wrong types with a :class:`ConfigError` that names the file and the field.
The same YAML files serve the nodes (via the parameter server), the CLI and the tests.
"""

import dataclasses
import typing
from pathlib import Path
from typing import Any, Mapping, Type, TypeVar, Union

import yaml

from npfield_ros1.errors import NPFieldError

T = TypeVar("T")


class ConfigError(NPFieldError, ValueError):
    """A configuration file or mapping that does not match its dataclass."""


def load_yaml(path: Union[str, Path], error=None, what: str = "config file"):
    """The parsed YAML of ``path``; a missing file or bad YAML raises ``error`` (default
    ConfigError) naming the path. Each caller checks the structure it expects."""
    path, error = Path(path), error or ConfigError
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise error("%s: %s not found" % (path, what)) from None
    except yaml.YAMLError as exc:
        raise error("%s: not valid YAML (%s)" % (path, exc)) from None


def read_yaml(path: Union[str, Path]) -> dict:
    path = Path(path)
    data = load_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError("%s: expected a mapping at the top level" % path)
    return data


def _coerce(value: Any, tp, where: str):
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError("%s: expected a mapping" % where)
        return from_dict(tp, value, where)
    if origin is Union:
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        return _coerce(value, args[0], where)
    if origin in (list, tuple, typing.List, typing.Tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError("%s: expected a list" % where)
        args = typing.get_args(tp)
        item = args[0] if args else Any
        out = [_coerce(v, item, "%s[%d]" % (where, i)) for i, v in enumerate(value)]
        return tuple(out) if origin is tuple else out
    if origin in (dict, typing.Dict):
        if not isinstance(value, Mapping):
            raise ConfigError("%s: expected a mapping" % where)
        return dict(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError("%s: expected a number, got %r" % (where, value))
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError("%s: expected an integer, got %r" % (where, value))
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError("%s: expected true or false, got %r" % (where, value))
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError("%s: expected a string, got %r" % (where, value))
        return value
    return value


def from_dict(cls: Type[T], data: Mapping, where: str = "config") -> T:
    """Build dataclass ``cls`` from ``data``; unknown or mistyped fields raise ConfigError."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError("%s: unknown field(s) %s (known: %s)" % (where, ", ".join(unknown), ", ".join(sorted(names))))
    kwargs = {k: _coerce(v, hints[k], "%s.%s" % (where, k)) for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        # A dataclass's own validation names the field; prefix where it sits (file, list index).
        if str(exc).startswith(where):
            raise
        raise ConfigError("%s: %s" % (where, exc)) from None
    except (TypeError, ValueError) as exc:
        raise ConfigError("%s: %s" % (where, exc)) from None


def to_dict(obj) -> dict:
    """Plain-data dict of a (nested) config dataclass, for manifests and checkpoints."""
    return dataclasses.asdict(obj)
