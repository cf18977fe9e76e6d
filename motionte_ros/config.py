# Copyright 2026 motionte_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Load YAML (or dicts) into frozen config dataclasses, rejecting unknown keys."""

import dataclasses
import json
from pathlib import Path
import typing
from typing import Any, Mapping, Type, TypeVar

import yaml

T = TypeVar('T')


def from_dict(cls: Type[T], values: Mapping[str, Any], where: str = '') -> T:
    """Build dataclass `cls` from a mapping; nested dataclasses and tuples are converted."""
    if not isinstance(values, Mapping):
        raise ValueError(f'{where or cls.__name__}: expected a mapping, got {values!r}')
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ValueError(f'{where or cls.__name__}: unknown keys {unknown}; '
                         f'expected some of {sorted(names)}')
    kwargs = {}
    for key, value in values.items():
        kwargs[key] = _convert(hints[key], value, f'{where}.{key}' if where else key)
    return cls(**kwargs)


def _convert(hint, value, where):
    if dataclasses.is_dataclass(hint) and isinstance(value, Mapping):
        return from_dict(hint, value, where)
    origin = typing.get_origin(hint)
    if origin is tuple and isinstance(value, (list, tuple)):
        args = typing.get_args(hint)
        inner = args[0] if args else Any
        return tuple(_convert(inner, v, where) for v in value)
    if hint is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def load_yaml(cls: Type[T], path, section: str = '') -> T:
    """Load a dataclass from a YAML file, optionally from one top-level section."""
    path = Path(path)
    with path.open() as f:
        data = yaml.safe_load(f) or {}
    if section:
        if section not in data:
            raise ValueError(f'{path}: no section {section!r}')
        data = data[section]
    return from_dict(cls, data, where=str(path))


def to_dict(config) -> dict:
    """Turn a config dataclass into plain Python types (for checkpoints and JSON)."""
    return dataclasses.asdict(config)


def write_json(path, data) -> Path:
    """Write results as indented JSON (what every `--json PATH` option writes); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, default=str))
    return path
