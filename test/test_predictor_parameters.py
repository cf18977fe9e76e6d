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

"""The predictor node's parameter table and its one check, without ROS."""

import math

from motionte_ros.online.predictor_parameters import PARAMETERS, validate_parameter
import pytest

HOSTILE_NUMBERS = (math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-300, 1e9, 100000)


def test_every_number_has_a_finite_range_and_every_text_or_list_a_length_limit():
    for name, spec in PARAMETERS.items():
        assert spec.description, name
        if isinstance(spec.default, bool):
            continue
        if isinstance(spec.default, (int, float)) or isinstance(spec.default, list):
            assert spec.low is not None and math.isfinite(spec.low), name
            assert math.isfinite(spec.high) and spec.low <= spec.high, name
        if isinstance(spec.default, (str, list)):
            assert spec.max_length is not None or spec.choices, name
        assert validate_parameter(name, spec.default) == '', name  # defaults are valid
        assert spec.constraints(), name


@pytest.mark.parametrize('name', [n for n, s in PARAMETERS.items() if s.low is not None
                                  and not isinstance(s.default, list)])
def test_hostile_numbers_are_refused_naming_parameter_value_and_range(name):
    spec = PARAMETERS[name]
    for value in HOSTILE_NUMBERS:
        value = type(spec.default)(value) if isinstance(spec.default, float) else value
        if isinstance(spec.default, int) and isinstance(value, float):
            continue  # an integer parameter cannot hold a float (rclpy refuses the type)
        if spec.low <= value <= spec.high:
            continue
        reason = validate_parameter(name, value)
        assert reason == f'{name} = {value!r} is outside its range ' \
                         f'[{spec.low:g}, {spec.high:g}]', (name, value)


def test_marker_horizons_refuse_nan_inf_huge_and_long_lists():
    assert validate_parameter('marker_horizons_ms', [math.nan]) == \
        'marker_horizons_ms[0] = nan is outside its range [1, 10000]'
    assert 'marker_horizons_ms[1] = nan' in validate_parameter('marker_horizons_ms',
                                                               [200.0, math.nan])
    assert 'inf' in validate_parameter('marker_horizons_ms', [math.inf])
    assert '1e+308' in validate_parameter('marker_horizons_ms', [1e308])
    assert 'outside' in validate_parameter('marker_horizons_ms', [-1.0])
    assert validate_parameter('marker_horizons_ms', [100.0] * 10000) == \
        'marker_horizons_ms has 10000 entries; it takes 1 to 16'
    assert validate_parameter('marker_horizons_ms', []) == \
        'marker_horizons_ms has 0 entries; it takes 1 to 16'
    assert validate_parameter('marker_horizons_ms', [1.0, 10000.0]) == ''
    for value in (math.nan, math.inf, 1e308, -1.0):
        assert 'markers_rate_hz' in validate_parameter('markers_rate_hz', value)
    assert validate_parameter('markers_rate_hz', 0.0) == ''  # 0: no markers


def test_strings_choices_and_mappings():
    assert validate_parameter('input_topic', '') == \
        'input_topic has 0 characters; it takes 1 to 256'
    assert 'frame' not in validate_parameter('model_path', 'x' * 5000)
    assert validate_parameter('model_path', 'x' * 5000) == \
        'model_path has 5000 characters; it takes 0 to 4096'
    assert validate_parameter('pose_array_body_id', 'p' * 300).startswith(
        'pose_array_body_id has 300 characters')
    assert "input_type must be one of ('skeleton'" in validate_parameter('input_type', 'x')
    assert 'unknown tracker preset' in validate_parameter('joint_mapping', 'kinect_v1')
    assert validate_parameter('uncertainty_samples', 1).startswith('uncertainty_samples = 1')
    assert validate_parameter('uncertainty_samples', 2) == ''
    assert validate_parameter('num_threads', 100000) == \
        'num_threads = 100000 is outside its range [1, 64]'
    assert validate_parameter('predict_rate_hz', 1e-300) == \
        'predict_rate_hz = 1e-300 is outside its range [0.1, 250]'


def test_no_value_and_wrong_kinds_are_refused_in_one_line():
    # rcl reads an empty list ([]) in a params file as no value (None).
    for name in PARAMETERS:
        reason = validate_parameter(name, None)
        assert reason.startswith(f'{name} has no value'), reason
    assert validate_parameter('joint_mapping', [True]) == 'joint_mapping takes a string, got list'
    assert validate_parameter('marker_horizons_ms', ['a']) == \
        "marker_horizons_ms[0] = 'a': marker_horizons_ms takes a list of numbers"
