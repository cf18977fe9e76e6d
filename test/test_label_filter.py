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

"""The label filter: evidence, one update by hand, steadiness and following a change."""

import math

from motionte_ros.online import label_filter
from motionte_ros.online.label_filter import LabelFilter, LabelFilterConfig
import numpy as np
import pytest

PERIOD_NS = 16_666_667  # 60 Hz
T0_NS = 1_000_000_000


def test_evidence_appends_the_threshold_so_its_argmax_is_the_raw_label():
    e = label_filter.evidence(np.array([0.5, 0.3, 0.2]), 0.6)
    np.testing.assert_allclose(e, [0.5, 0.3, 0.2, 0.6])
    assert int(np.argmax(e)) == 3  # top 0.5 < 0.6: unknown
    raw = label_filter.action_label(np.array([0.5, 0.3, 0.2]), ('a', 'b', 'c'), 'unknown', 0.6)
    assert (raw.label, raw.smoothed, raw.confidence) == ('unknown', False, pytest.approx(0.5))
    assert raw.labels == ('a', 'b', 'c', 'unknown')
    np.testing.assert_allclose(raw.raw_probabilities, [0.5, 0.3, 0.2, 0.0])
    known = label_filter.action_label(np.array([0.7, 0.2, 0.1]), ('a', 'b', 'c'), 'unknown',
                                      0.6)
    assert known.label == 'a'


def test_one_update_by_hand():
    config = LabelFilterConfig(switch_rate_hz=0.5, evidence_interval_s=0.1)
    f = LabelFilter(3, config)
    first = f.update(np.array([0.6, 0.3, 0.1]), T0_NS)  # uniform prior, whole observation
    np.testing.assert_allclose(first, [0.6, 0.3, 0.1])
    dt_s = 0.05
    second = f.update(np.array([0.2, 0.7, 0.1]), T0_NS + int(dt_s * 1e9))
    stay = math.exp(-0.5 * dt_s)
    prior = stay * np.array([0.6, 0.3, 0.1]) + (1 - stay) / 3
    expected = prior * np.array([0.2, 0.7, 0.1]) ** (dt_s / 0.1)
    np.testing.assert_allclose(second, expected / expected.sum(), rtol=1e-9)


def test_a_brief_flicker_does_not_change_the_label_but_a_lasting_change_does():
    # A slow prior with a strong hysteresis (the default leaves brief flickers to the
    # classifier's pooled history, models/classifier.FeatureHistory).
    f = LabelFilter(3, LabelFilterConfig(switch_rate_hz=5.0, evidence_interval_s=0.05,
                                         hysteresis=10.0))
    a, b = np.array([0.8, 0.1, 0.1]), np.array([0.1, 0.8, 0.1])
    stamps = T0_NS + PERIOD_NS * np.arange(600)
    labels = []
    for i, stamp in enumerate(stamps):
        # 3 s of a with a 0.1 s flicker to b at 1.5 s, then 7 s of b.
        e = b if (90 <= i < 96 or i >= 180) else a
        f.update(e, int(stamp))
        labels.append(f.index)
    assert labels[:180] == [0] * 180  # the flicker is smoothed away
    switched = labels.index(1, 180)
    assert (switched - 180) / 60 <= 0.5  # the real change is followed within 0.5 s
    assert labels[switched:] == [1] * (600 - switched)


def test_the_filter_does_not_depend_on_the_forecast_rate():
    a, b = np.array([0.7, 0.2, 0.1]), np.array([0.2, 0.7, 0.1])

    def switch_time(rate_hz):
        f = LabelFilter(3)
        period_ns = int(1e9 / rate_hz)
        for i in range(int(6 * rate_hz)):
            t_s = i / rate_hz
            f.update(a if t_s < 3 else b, T0_NS + i * period_ns)
            if f.index == 1:
                return t_s - 3
        return None
    at_60_hz = switch_time(60)
    assert at_60_hz is not None  # the change is followed at all
    assert at_60_hz == pytest.approx(switch_time(30), abs=0.05)


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError, match='switch_rate_hz'):
        LabelFilterConfig(switch_rate_hz=0)
    with pytest.raises(ValueError, match='evidence_interval_s'):
        LabelFilterConfig(evidence_interval_s=-1)


def test_hysteresis_keeps_the_label_through_a_near_tie():
    a, b = np.array([0.52, 0.48, 0.0]), np.array([0.48, 0.52, 0.0])
    # start_belief 0: the near tie never reaches the default start belief; this is about
    # the label once started.
    plain = LabelFilter(3, LabelFilterConfig(hysteresis=1.0, start_belief=0.0))
    sticky = LabelFilter(3, LabelFilterConfig(hysteresis=2.0, start_belief=0.0))
    flips = {id(plain): 0, id(sticky): 0}
    last = {}
    for i in range(300):
        # A neutral first window, then the top class alternates every 0.25 s.
        e = np.array([0.5, 0.5, 0.0]) if i == 0 else a if ((i + 7) // 15) % 2 == 0 else b
        for f in (plain, sticky):
            f.update(e, T0_NS + i * PERIOD_NS)
            flips[id(f)] += int(id(f) in last and last[id(f)] != f.index)
            last[id(f)] = f.index
    assert flips[id(plain)] >= 10 and flips[id(sticky)] == 0
    with pytest.raises(ValueError, match='hysteresis'):
        LabelFilterConfig(hysteresis=0.5)


def test_a_new_body_is_unknown_until_a_belief_reaches_the_start_threshold():
    # Ten classes and unknown; the first windows favour class 3 weakly (its belief after
    # the first window is 0.39, as the shipped classifier gives a new body), then clearly.
    weak = np.full(11, 0.48 / 9)
    weak[3], weak[10] = 0.39, 0.13
    strong = np.full(11, 0.02)
    strong[3], strong[10] = 0.7, 0.12
    f = LabelFilter(11)
    published, beliefs = [], []
    for i in range(12):
        belief = f.update(weak if i < 3 else strong, T0_NS + i * PERIOD_NS)
        published.append(f.index)
        beliefs.append(belief[3])
    assert beliefs[0] == pytest.approx(0.39, abs=0.01)
    # unknown (index 10) while class 3's belief is under the start belief (0.6 by
    # default), then class 3 and no other: one change.
    first_known = published.index(3)
    assert all(b < 0.6 for b in beliefs[:first_known]) and beliefs[first_known] >= 0.6
    assert published[:first_known] == [10] * first_known and first_known >= 1
    assert published[first_known:] == [3] * (12 - first_known)
    assert LabelFilterConfig().start_belief == 0.6
    with pytest.raises(ValueError, match='start_belief'):
        LabelFilterConfig(start_belief=1.5)
