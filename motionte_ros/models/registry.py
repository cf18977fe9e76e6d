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

"""
Every model by name: the one place that maps a name to a class and its config.

A temporal encoder's config holds its shared part as one `HeadConfig`
(models/base.py); config dicts, YAML `model_config` sections and checkpoints
hold the head's keys flat beside the encoder's own (`velocity_residual: true`
next to `joint_units: 20`), as every checkpoint written before `HeadConfig`
existed does.  `make_config` reads that flat form (or a nested `head`) into
the new shape and `config_dict` writes it back, so the two round-trip.
"""

import dataclasses
from typing import Any, Dict, Mapping, Tuple, Type

from motionte_ros.config import from_dict, to_dict
from motionte_ros.models.base import flatten_head, HEAD_FIELDS, nest_head
from motionte_ros.models.baselines import BaselineConfig, ConstantVelocity, ZeroVelocity
from motionte_ros.models.c_te import CTE, CTEConfig
from motionte_ros.models.gru import GRUConfig, ResidualGRU
from motionte_ros.models.h_te import HTE, HTEConfig
from motionte_ros.models.s_te import STE, STEConfig
from motionte_ros.models.simlpe import SiMLPe, SiMLPeConfig
from torch import nn

# name -> (model class, config dataclass)
MODELS: Dict[str, Tuple[Type[nn.Module], type]] = {
    's_te': (STE, STEConfig),
    'c_te': (CTE, CTEConfig),
    'h_te': (HTE, HTEConfig),
    'zero_velocity': (ZeroVelocity, BaselineConfig),
    'constant_velocity': (ConstantVelocity, BaselineConfig),
    'gru': (ResidualGRU, GRUConfig),           # Martinez et al. 2017 (models/gru.py)
    'simlpe': (SiMLPe, SiMLPeConfig),          # siMLPe-style MLP (models/simlpe.py)
}
TEMPORAL_ENCODERS: Tuple[str, ...] = ('s_te', 'c_te', 'h_te')
BASELINES: Tuple[str, ...] = ('zero_velocity', 'constant_velocity')
# Trained baselines from the literature: scored beside the temporal encoders, never one.
LEARNED_BASELINES: Tuple[str, ...] = ('gru', 'simlpe')


def config_class(name: str) -> type:
    """Return the config dataclass of model `name`."""
    if name not in MODELS:
        raise ValueError(f'unknown model {name!r}; expected one of {sorted(MODELS)}')
    return MODELS[name][1]


def _has_head(cls: type) -> bool:
    return any(f.name == 'head' for f in dataclasses.fields(cls))


def make_config(name: str, values: Mapping[str, Any] = None):
    """Build the frozen config of model `name` from a dict (unknown keys are an error)."""
    cls, where = config_class(name), f'model {name}'
    values = dict(values or {})
    if not _has_head(cls):
        return from_dict(cls, values, where=where)
    known = ({f.name for f in dataclasses.fields(cls)} - {'head'}) | set(HEAD_FIELDS)
    unknown = sorted(set(values) - known - {'head'})
    if unknown:
        raise ValueError(f'{where}: unknown keys {unknown}; expected some of {sorted(known)}')
    return from_dict(cls, nest_head(values, where), where=where)


def build(name: str, config: Mapping[str, Any] = None) -> nn.Module:
    """Build model `name` from its config dict (missing keys take the defaults)."""
    values = make_config(name, config)  # raises on an unknown name or key
    return MODELS[name][0](values)


def config_dict(model: nn.Module) -> Dict[str, Any]:
    """Return the plain-dict config a model was built from, head keys flat (as files hold it)."""
    return flatten_head(to_dict(model.config))


def name_of(model: nn.Module) -> str:
    """Return the registry name of a model instance."""
    for name, (cls, _) in MODELS.items():
        if type(model) is cls:
            return name
    raise ValueError(f'{type(model).__name__} is not a registered model')
