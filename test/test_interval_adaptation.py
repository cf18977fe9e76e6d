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

"""The per-body online sigma scale: where it settles, how fast, and what it scores."""

import math

from motionte_ros.online.interval_adaptation import IntervalAdaptation, IntervalAdaptationConfig
import numpy as np
import pytest

J, K = 24, 20
T0_NS = 1_700_000_000_000_000_000
PERIOD_NS = 16_666_667


def _run(error_std_m, sigma_m, seconds, fps=60.0, config=IntervalAdaptationConfig(), seed=0):
    """
    Stream still forecasts (zeros) of sigma_m against poses of Gaussian error; return it.

    sigma_m: a number or one per horizon frame (K,); the poses' error std is
    error_std_m whatever the horizon.
    """
    rng = np.random.default_rng(seed)
    adaptation = IntervalAdaptation(config, K, PERIOD_NS, J)
    valid = np.ones(J, dtype=bool)
    sigma = np.broadcast_to(np.reshape(sigma_m, (-1, 1)), (K, J))
    for i in range(int(seconds * fps)):
        stamp = T0_NS + int(round(i * 1e9 / fps))
        adaptation.observe(stamp, rng.normal(0.0, error_std_m, (J, 3)), valid)
        adaptation.remember(stamp, np.zeros((K, J, 3)), sigma)
    return adaptation


def test_the_scale_settles_where_plus_minus_one_sigma_holds_its_level():
    # Errors twice the stated sigma: +-1 sigma holds 68.27% once sigma is doubled.
    adaptation = _run(error_std_m=0.02, sigma_m=0.01, seconds=60)
    assert adaptation.scale == pytest.approx(2.0, rel=0.1)
    assert adaptation.scored > 0
    # Errors as stated: it stays near 1.
    assert _run(0.01, 0.01, 60).scale == pytest.approx(1.0, rel=0.1)
    # Errors half the stated sigma: sigma shrinks.
    assert _run(0.005, 0.01, 60).scale == pytest.approx(0.5, rel=0.1)


def test_gain_zero_keeps_the_stored_sigma_and_max_factor_bounds_it():
    frozen = IntervalAdaptationConfig(gain_per_s=0.0, horizon_gain_per_s=0.0)
    assert np.all(_run(0.05, 0.01, 10, config=frozen).scale == 1.0)
    fast = IntervalAdaptationConfig(gain_per_s=5.0, horizon_gain_per_s=5.0, max_factor=3.0)
    bounded = _run(1.0, 0.01, 30, config=fast)
    assert bounded.scale == pytest.approx(3.0)


def test_the_bands_learn_how_the_error_for_its_sigma_changes_with_the_horizon():
    # The stated sigma grows with the horizon, the true error does not: the far
    # frames need a smaller scale than the near ones.
    sigma = np.linspace(0.005, 0.02, K)
    shared = _run(0.01, sigma, 60, config=IntervalAdaptationConfig(horizon_gain_per_s=0.0)).scale
    assert np.ptp(shared) == 0.0  # one term: the same scale at every frame
    banded = _run(0.01, sigma, 60, config=IntervalAdaptationConfig(horizon_gain_per_s=1.0,
                                                                   horizon_bands=4))
    assert len(set(banded.scale.tolist())) == 4  # one scale per band of 5 frames
    assert banded.scale[0] > 1.3 and banded.scale[-1] < 0.8
    # Each band's scale times the stated sigma comes near the true error (68.27%: 1 std).
    np.testing.assert_allclose((banded.scale * sigma).reshape(4, 5).mean(1), 0.01, rtol=0.2)


def test_the_input_rate_does_not_change_how_fast_it_adapts():
    slow = IntervalAdaptationConfig(gain_per_s=0.6, horizon_gain_per_s=0.0)
    at_60 = _run(0.02, 0.01, 2, fps=60.0, config=slow).scale[0]
    at_30 = _run(0.02, 0.01, 2, fps=30.0, config=slow).scale[0]
    assert 1.1 < at_60 < 1.9  # still moving after 2 s
    assert math.log(at_30) == pytest.approx(math.log(at_60), rel=0.15)


def test_a_forecast_is_read_at_the_observed_time_between_its_frames():
    config = IntervalAdaptationConfig(gain_per_s=1.0)
    adaptation = IntervalAdaptation(config, K, PERIOD_NS, J)
    # Frame k of the forecast puts every coordinate at k cm; sigma 1 mm.
    forecast = np.broadcast_to(np.arange(K)[:, None, None] * 0.01, (K, J, 3)).copy()
    assert adaptation.remember(T0_NS, forecast, np.full((K, J), 0.001))
    assert not adaptation.remember(T0_NS + PERIOD_NS, forecast, np.ones((K, J)))  # too soon
    valid = np.ones(J, dtype=bool)
    # Halfway between frames 3 and 4 (4.5 periods after the stamp): 3.5 cm, inside.
    assert adaptation.observe(T0_NS + int(4.5 * PERIOD_NS), np.full((J, 3), 0.035), valid) == 1
    inside = adaptation.log_shared
    assert inside < 0  # no miss: the scale shrinks
    # The same pose read against frame 10 is outside: the scale grows again.
    adaptation.observe(T0_NS + 11 * PERIOD_NS, np.full((J, 3), 0.035), valid)
    assert adaptation.log_shared > inside
    # Missing joints are not scored; the root never is.
    only_root = np.zeros(J, dtype=bool)
    only_root[0] = True
    assert adaptation.observe(T0_NS + 12 * PERIOD_NS, np.zeros((J, 3)), only_root) == 0
    # After its last frame a forecast is forgotten.
    assert adaptation.observe(T0_NS + (K + 2) * PERIOD_NS, np.zeros((J, 3)), valid) == 0
    assert not adaptation.used.any()


@pytest.mark.parametrize('field, value', [('gain_per_s', -1.0), ('target_coverage', 1.0),
                                          ('sample_interval_s', 0.0), ('max_factor', 0.5)])
def test_bad_values_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        IntervalAdaptationConfig(**{field: value})


def test_the_coverage_benchmark_scores_static_and_adapted_intervals(tiny_checkpoint,
                                                                    monkeypatch):
    import importlib.util
    from pathlib import Path
    from motionte_ros.models import checkpoint
    from motionte_ros.body import skeleton
    path = Path(__file__).resolve().parents[1] / 'bench' / 'bench_coverage.py'
    spec = importlib.util.spec_from_file_location('bench_coverage', path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    ckpt = checkpoint.load(tiny_checkpoint)
    rng = np.random.default_rng(0)
    t = np.arange(240)[:, None, None] / 60.0
    rest = skeleton.rest_pose_m()
    recordings = [(f'r{i}', rest + 0.05 * np.sin(2 * np.pi * (0.5 + i) * t
                                                 + rng.uniform(0, 6, (24, 3))))
                  for i in range(2)]
    monkeypatch.setattr(bench, 'load', lambda split, data=None: (recordings, 60.0))
    result = bench.run(ckpt, 'val', samples=4, stride_frames=2, gains=[2.4],
                       horizon_gains=[0.0], sigma_factors=[1.0, 2.0])
    # Forecasts every 2nd frame from the 0.25 s warm-up on whose whole future is recorded.
    per = len(range(15, 240 - ckpt.output_frames, 2))
    assert result['recordings'] == 2 and result['forecasts'] == 2 * per
    by = {(v['name'], v['sigma_factor']): v for v in result['variants']}
    static, doubled = by[('static', 1.0)], by[('static', 2.0)]
    # Wider intervals hold more; the tiny model's raw spread is far too narrow, so the
    # adaptation widens the intervals and holds more than the static ones.
    for p in static['mean']:
        assert doubled['mean'][p] >= static['mean'][p]
        assert by[('gain 2.4+0/s', 1.0)]['mean'][p] > static['mean'][p]
    assert result['selection']['variant'] == 'gain 2.4+0/s'
    assert 'pick' in bench.format_table(result)
