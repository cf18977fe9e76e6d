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

"""A zone read against a forecast: distances, the time to entry and its confidence."""

import math

from motionte_ros.online.zone import distance_m, read_forecast, ZoneConfig
import numpy as np
import pytest

BOX = ZoneConfig(shape='box', center_m=(2.0, 0.0, 1.0), size_m=(1.0, 2.0, 2.0))
CYLINDER = ZoneConfig(shape='cylinder', center_m=(2.0, 0.0, 1.0), size_m=(1.0, 1.0, 2.0),
                      radius_m=0.5)
PERIOD_S = 1 / 60


def test_distances_to_a_box_and_a_cylinder():
    points = np.array([[2.0, 0.0, 1.0],     # centre: inside both
                       [0.5, 0.0, 1.0],     # 1 m before the box's face, 1 m from the cylinder
                       [2.0, 0.0, 2.5],     # 0.5 m above both
                       [3.5, 1.5, 1.0]])    # beyond a box edge; diagonal from the cylinder
    np.testing.assert_allclose(distance_m(BOX, points),
                               [0.0, 1.0, 0.5, math.hypot(1.0, 0.5)])
    np.testing.assert_allclose(distance_m(CYLINDER, points),
                               [0.0, 1.0, 0.5, math.hypot(1.5, 1.5) - 0.5])


def _walk(speed_mps, frames=60, start_x_m=0.0):
    """Return a forecast (K, 2, 3): two joints 0.3 m apart in x, moving along +x."""
    t = PERIOD_S * np.arange(1, frames + 1)
    lead = np.stack([start_x_m + speed_mps * t, 0 * t, 1.0 + 0 * t], axis=1)
    return np.stack([lead - [0.3, 0.0, 0.0], lead], axis=1)


@pytest.mark.parametrize('zone', [BOX, CYLINDER], ids=['box', 'cylinder'])
def test_the_time_to_entry_is_when_the_leading_joint_reaches_the_zone(zone):
    # Leading joint from x = 0 at 1 m/s: it reaches the face at x = 1.5 m after 1.5 s.
    forecast = _walk(1.0, frames=120)
    reading = read_forecast(zone, forecast, PERIOD_S)
    assert reading.entering and reading.entry_joint == 1
    assert reading.time_to_entry_s == pytest.approx(1.5, abs=PERIOD_S)
    assert reading.min_distance_m == 0.0
    # Slower: no entry within the forecast; the least distance is at its end.
    slow = read_forecast(zone, _walk(0.5, frames=120), PERIOD_S)
    assert not slow.entering and slow.time_to_entry_s == math.inf and slow.entry_joint == -1
    assert slow.min_distance_m == pytest.approx(0.5, abs=1e-9)
    assert slow.min_distance_time_s == pytest.approx(2.0)


def test_sigma_and_the_confidence_bring_the_entry_forward():
    forecast = _walk(1.0, frames=120)
    sigma = np.full(forecast.shape, 0.1)
    plain = read_forecast(BOX, forecast, PERIOD_S).time_to_entry_s
    at_95 = read_forecast(BOX, forecast, PERIOD_S, sigma).time_to_entry_s
    at_99 = read_forecast(ZoneConfig(**{**BOX.__dict__, 'confidence': 0.99}), forecast,
                          PERIOD_S, sigma).time_to_entry_s
    # 1.645 and 2.326 sigma (0.1 m) ahead at 1 m/s.
    assert plain - at_95 == pytest.approx(0.1645, abs=PERIOD_S)
    assert plain - at_99 == pytest.approx(0.2326, abs=PERIOD_S)
    margin = ZoneConfig(**{**BOX.__dict__, 'margin_m': 0.2})
    assert plain - read_forecast(margin, forecast, PERIOD_S).time_to_entry_s == \
        pytest.approx(0.2, abs=PERIOD_S)


def test_an_observed_joint_in_the_zone_enters_now_and_missing_joints_are_left_out():
    forecast = _walk(1.0, frames=30)
    observed = np.array([[np.nan, np.nan, np.nan], [2.0, 0.0, 1.0]])
    reading = read_forecast(BOX, forecast, PERIOD_S, observed_m=observed)
    assert reading.entering and reading.time_to_entry_s == 0.0 and reading.entry_joint == 1
    forecast[:, 1] = np.nan  # the leading joint missing: the other one is read
    assert read_forecast(BOX, forecast, PERIOD_S).min_distance_m == pytest.approx(
        1.5 + 0.3 - 0.5, abs=1e-9)


@pytest.mark.parametrize('field, value', [('shape', 'sphere'), ('size_m', (1.0, 0.0, 1.0)),
                                          ('radius_m', 0.0), ('margin_m', -0.1),
                                          ('confidence', 1.0), ('center_m', (0.0, np.nan, 0.0))])
def test_bad_zones_are_rejected_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ZoneConfig(**{field: value})
