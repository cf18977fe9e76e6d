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

"""The representation experiments on a tiny checkpoint, synthetic motion and small fixtures."""

import math
import os
from pathlib import Path

from motionte_ros.body import skeleton
from motionte_ros.data import labels, preprocess
from motionte_ros.data.readers import read_recording
from motionte_ros.data.synthetic import synthetic_windows
from motionte_ros.models import checkpoint
from motionte_ros.models import uncertainty
from motionte_ros.representation import calibration, classification, corpus, dsae
from motionte_ros.representation import cli as represent_cli
from motionte_ros.representation import finetune, missing_limbs, pictures
from motionte_ros.training import evaluate
from motionte_ros.training.tiny import make_tiny_checkpoint
import numpy as np
import pytest
import torch

torch.set_num_threads(1)
FIXTURES = Path(__file__).resolve().parent / 'fixtures'
FPS = 60.0


def shared_data() -> Path:
    """Return ../shared/data (or $MOTIONTE_DATA), skipping the test when it is absent."""
    root = Path(os.environ.get('MOTIONTE_DATA')
                or Path(__file__).resolve().parents[1].parent / 'shared' / 'data')
    if not (root / 'cmu' / 'INDEX.tsv').is_file():
        pytest.skip(f'no shared data at {root}')
    return root


@pytest.fixture(scope='module')
def tiny(tmp_path_factory) -> Path:
    return make_tiny_checkpoint(tmp_path_factory.mktemp('tiny') / 'tiny.pt')


@pytest.fixture(scope='module')
def windows():
    return synthetic_windows(96, seed=3)


def _recording(name, label, frames, freq_hz, seed, split='train'):
    """Return a synthetic normalised recording: joints swing at `freq_hz` as its class says."""
    style = np.random.default_rng(label)  # the class's motion; the recording adds noise
    t_s = np.arange(frames)[:, None, None] / FPS
    amp = style.uniform(0.05, 0.15, size=(1, skeleton.NUM_JOINTS, 3))
    phase = style.uniform(0, 2 * np.pi, size=(1, skeleton.NUM_JOINTS, 3))
    start = np.random.default_rng(seed).uniform(0, 2 * np.pi)
    motion = (amp * np.sin(2 * np.pi * freq_hz * t_s + phase + start)).astype(np.float32)
    motion += 0.01 * np.random.default_rng(seed).normal(size=motion.shape).astype(np.float32)
    motion[:, 0] = 0.0
    return corpus.LabelledRecording(name, label, split, motion - motion.mean(axis=0),
                                    skeleton.rest_pose_m().astype(np.float32))


# ------------------------------------------------------------------ corpus


def test_windows_ending_at_repeats_the_first_frame():
    positions = np.arange(5, dtype=np.float32)[:, None, None] * np.ones((1, 24, 3), np.float32)
    ends = corpus.window_ends(5, 1, 10, 2)
    assert ends.tolist() == [1, 3]
    w = corpus.windows_ending_at(positions, ends, 3)  # (2, 3, 24, 3)
    assert w[:, :, 0, 0].tolist() == [[0, 0, 1], [1, 2, 3]]


def test_split_holds_out_unseen_recordings_first_and_never_a_lone_one():
    recs = [_recording(f'w{i}', 0, 50, 1.0, i, 'val' if i == 3 else 'train')
            for i in range(4)] + [_recording('c0', 4, 50, 1.0, 9)]
    train, heldout = corpus.split_recordings(recs, 0.25, seed=0)
    assert heldout == [3]                       # the only walk the encoders did not see
    assert train == [0, 1, 2, 4]                # the single cartwheel trains only
    with pytest.raises(AssertionError, match='heldout_fraction'):
        corpus.split_recordings(recs, 1.0, seed=0)


def test_amc_and_bvh_of_one_trial_are_copies_and_another_trial_is_not():
    def labelled(path, **options):
        rec = read_recording(path, **options)
        norm, _, mean = preprocess.normalize(preprocess.resample(rec.positions_m, rec.fps, FPS))
        return corpus.LabelledRecording(rec.name, 0, 'train', norm.astype(np.float32),
                                        mean.astype(np.float32))
    amc = labelled(FIXTURES / 'cmu/asfamc/07/07_03.amc', fps=120.0)
    bvh = labelled(FIXTURES / 'cmu/bvh/07/07_03.bvh', fps=120.0)
    other = labelled(FIXTURES / 'cmu/bvh/35/35_17.bvh', fps=120.0)
    assert corpus.is_copy(amc, bvh)
    assert not corpus.is_copy(amc, other)
    shifted = corpus.LabelledRecording('s', 0, 'train', np.roll(amc.positions_m, 15, axis=0),
                                       amc.mean_pose_m)
    assert not corpus.is_copy(amc, shifted)


def test_expmap_fixture_is_read_labelled_and_normalised():
    recs = corpus.read_expmap_recordings(FIXTURES / 'expmap', FPS)
    assert [r.name for r in recs] == ['cmu_expmap/test/walking_1']
    rec = recs[0]
    assert rec.action == 'walking' and rec.encoder_split == 'test'
    assert rec.num_frames == 30  # 60 frames at 120 Hz less the T-pose, at 60 Hz
    np.testing.assert_allclose(rec.positions_m.mean(axis=0), 0.0, atol=1e-5)


# ----------------------------------------------------------- classification


def test_confusion_matrix_and_scores_by_hand():
    m = classification.confusion_matrix(np.array([0, 0, 1, 1, 1]), np.array([0, 1, 1, 1, 0]),
                                        3)
    assert m.tolist() == [[1, 1, 0], [1, 2, 0], [0, 0, 0]]
    s = classification.scores_of(m)
    assert s['accuracy'] == pytest.approx(3 / 5)
    assert s['balanced_accuracy'] == pytest.approx((1 / 2 + 2 / 3) / 2)  # class 2 untested
    assert set(s['recall']) == {labels.CLASS_NAMES[0], labels.CLASS_NAMES[1]}


def test_classifier_separates_separable_features():
    rng = np.random.default_rng(0)
    y = rng.integers(0, 3, size=300)
    x = rng.normal(size=(300, 5)).astype(np.float32) + 5.0 * np.eye(5)[y]
    clf = classification.fit_classifier(x, y, 10, epochs=150, batch_size=64, seed=0)
    assert clf.config.num_classes == 10 and clf.config.hidden_units == (50, 20)
    assert (classification.predict_classes(clf, x) == y).mean() > 0.95


def test_classify_runs_every_row_on_synthetic_recordings(tiny, tmp_path):
    freqs = {0: 0.6, 1: 1.8, 2: 3.0}
    recs = [_recording(f'{label}_{i}', label, 220, f, 10 * label + i)
            for label, f in freqs.items() for i in range(4)]
    config = classification.ClassifyConfig(
        include_expmap=False, epochs=40, batch_size=64, max_train_steps_per_class=200,
        test_seconds=3.0,
        dsae_config={'hidden_units': [32, 16], 'code_units': 8, 'epochs': 1},
        dsae_max_clips=500, num_threads=1)
    result = classification.run([tiny], config, out_dir=tmp_path, recordings=recs, fps=FPS)
    rows = {(r['model'], r['layer']): r for r in result['rows']}
    assert set(rows) == {('raw', 'window'), ('tiny', 'lower'), ('tiny', 'bottleneck'),
                         ('tiny', 'upper'), ('dsae', 'code')}
    assert rows[('raw', 'window')]['units'] == 100 * 72
    assert rows[('tiny', 'bottleneck')]['units'] == 8
    # Three clearly different frequencies: the raw window must tell them apart.
    assert rows[('raw', 'window')]['accuracy'] > 0.8
    # One held-out recording per action, tested on its first 3 s (frames 29..179, stride 2).
    assert result['test_steps'] == 3 * len(range(29, 180, 2))
    for r in result['rows']:
        assert np.array(r['confusion']).sum() == result['test_steps']
        assert (tmp_path / f"confusion_{r['model']}_{r['layer']}.png").is_file()
    assert 'accuracy' in classification.format_table(result)


def test_dsae_is_sized_to_a_parameter_budget_and_learns():
    # 864 -> 10 -> 5 -> 3 and back: (864*10+10) + (10*5+5) + (5*3+3) + mirror.
    encoder = (864 * 10 + 10) + (10 * 5 + 5) + (5 * 3 + 3)
    decoder = (3 * 5 + 5) + (5 * 10 + 10) + (10 * 864 + 864)
    assert dsae.parameter_count(864, (10, 5), 3) == encoder + decoder
    w, half = dsae.hidden_units_for_parameters(2_500_000, 864, 100)
    assert half == w // 2
    assert abs(dsae.parameter_count(864, (w, half), 100) - 2_500_000) < 0.01 * 2_500_000
    clips = synthetic_windows(64, seed=1).inputs[:, :12]
    config = dsae.DSAEConfig(hidden_units=(32, 16), code_units=8, epochs=1)
    untrained = dsae.DeepSparseAutoencoder(config)
    model, _ = dsae.train_dsae(clips, dsae.DSAEConfig(hidden_units=(32, 16), code_units=8,
                                                      epochs=30, lr=3e-3))
    x = torch.from_numpy(clips)
    with torch.no_grad():
        before = float(((untrained(x)[0] - x) ** 2).mean())
        after = float(((model(x)[0] - x) ** 2).mean())
        assert model.encode(x).shape == (64, 8)
    assert after < 0.5 * before
    with pytest.raises(AssertionError, match='expected clips'):
        model.encode(x[:, :5])


# ------------------------------------------------------------ missing limbs


def test_zero_limb_zeroes_exactly_that_limb():
    x = torch.ones(2, 4, 24, 3)
    out = missing_limbs.zero_limb(x, 'right_arm')
    joints = list(skeleton.LIMB_JOINT_INDICES['right_arm'])
    assert float(out[:, :, joints].abs().sum()) == 0.0
    others = [j for j in range(24) if j not in joints]
    assert torch.equal(out[:, :, others], x[:, :, others])
    assert float(x.sum()) == 2 * 4 * 24 * 3  # the input is untouched
    with pytest.raises(ValueError, match='unknown limb'):
        missing_limbs.zero_limb(x, 'tail')


def test_missing_limb_prediction_ignores_that_limb_and_is_scored(tiny, windows):
    model = checkpoint.load(tiny).model
    masked = missing_limbs.WithoutLimb(model, 'left_leg')
    x = torch.from_numpy(windows.inputs[:4])
    noisy = x.clone()
    noisy[:, :, list(skeleton.LIMB_JOINT_INDICES['left_leg'])] += 1.0
    with torch.no_grad():
        assert torch.equal(masked(x), masked(noisy))
        assert not torch.equal(model(x), model(noisy))
    config = missing_limbs.LimbsConfig(limbs=('left_leg', 'trunk'), windows_per_action=0,
                                       num_threads=1)
    result = missing_limbs.run([tiny], config, windows=windows, fps=FPS)
    table = result['models']['tiny']
    assert set(table) == {'intact', 'left_leg', 'trunk', 'path'}
    assert set(result['models']) == {'tiny', 'zero_velocity'}
    reference = evaluate.score({'m': model}, windows, np.arange(len(windows)), FPS)
    assert table['intact']['average'] == pytest.approx(reference['m']['average'])
    assert table['left_leg']['average'] != table['intact']['average']
    assert 'left_leg' in missing_limbs.format_table(result)


# ------------------------------------------------------------- fine-tuning


def test_drop_limbs_removes_one_whole_limb_per_window():
    x = torch.ones(6, 3, 24, 3)
    out = finetune.drop_limbs(x, 1.0, torch.Generator().manual_seed(0))
    for b in range(6):
        zero = torch.nonzero(out[b, 0, :, 0] == 0).flatten().tolist()
        assert tuple(zero) in {tuple(sorted(j)) for j in skeleton.LIMB_JOINT_INDICES.values()}
        assert torch.equal(out[b, 1:, zero], torch.zeros_like(out[b, 1:, zero]))
    assert torch.equal(finetune.drop_limbs(x, 0.0, torch.Generator()), x)


def test_finetune_reports_before_after_and_writes_a_checkpoint(tiny, windows, tmp_path):
    config = finetune.FinetuneConfig(action='walking', epochs=2, batch_size=16, lr=3e-3,
                                     windows_per_action=0, limb_dropout=0.5, num_threads=1)
    out = tmp_path / 'tuned.pt'
    result = finetune.run(tiny, config, output=out, train_windows=windows,
                          test_windows=windows, fps=FPS)
    reference = evaluate.score({'m': checkpoint.load(tiny).model}, windows,
                               np.arange(len(windows)), FPS)
    assert result['action']['before'] == pytest.approx(reference['m']['per_action']['walking'])
    assert result['action']['after'] != result['action']['before']
    assert result['train_windows'] == int((windows.labels == 0).sum())
    assert set(result['average']) == {'before', 'after', 'zero_velocity'}
    tuned = checkpoint.load(out)
    assert tuned.model_name == 'h_te' and tuned.classifier is None
    assert tuned.train_config['finetune']['action'] == 'walking'
    with pytest.raises(ValueError, match='unknown action'):
        finetune.run(tiny, finetune.FinetuneConfig(action='boxing'), train_windows=windows,
                     test_windows=windows, fps=FPS)
    # The loss norm reaches the training loss: joint distances train a different model.
    results = {}
    for norm in ('squared', 'euclidean'):
        tuned_config = finetune.FinetuneConfig(action='walking', epochs=1, batch_size=16,
                                               lr=3e-3, windows_per_action=0, num_threads=1,
                                               loss_norm=norm)
        results[norm] = finetune.run(tiny, tuned_config, train_windows=windows,
                                     test_windows=windows, fps=FPS)['action']['after']
    assert results['squared'] != results['euclidean']


# ------------------------------------------------------------- calibration


def test_coverage_and_fitted_scale_by_hand():
    z = np.array([[[0.5], [3.0]], [[1.5], [1.0]]])  # (N=2, T=2, 1)
    assert calibration.coverage_per_frame(z, 1).tolist() == [0.5, 0.5]
    assert calibration.coverage_per_frame(z, 2).tolist() == [1.0, 0.5]
    assert calibration.coverage_per_frame(z, 1, [2.0, 1.0]).tolist() == [1.0, 0.5]
    rng = np.random.default_rng(0)
    wide = np.abs(rng.normal(scale=2.0, size=(20000, 2, 3)))
    assert calibration.coverage_per_frame(wide, 1).mean() == pytest.approx(0.383, abs=0.01)
    scale = calibration.fit_scale(wide)
    np.testing.assert_allclose(scale, 2.0, rtol=0.03)
    np.testing.assert_allclose(calibration.coverage_per_frame(wide, 2, scale),
                               calibration.GAUSSIAN_2SD, atol=0.01)
    assert calibration.GAUSSIAN_1SD == pytest.approx(0.6827, abs=1e-4)


def test_stated_intervals_of_heavy_tailed_errors_hold_what_they_claim():
    rng = np.random.default_rng(1)
    z = np.abs(rng.laplace(scale=3.0, size=(20000, 2, 3)))  # |error| / raw sigma
    scale = calibration.fit_scale(z)
    # One scale: 1 sd holds 68.3% but 2 sd far from 95.4% (Laplace: 91.5%).
    assert calibration.coverage_per_frame(z, 1, scale).mean() == pytest.approx(
        calibration.GAUSSIAN_1SD, abs=0.01)
    assert calibration.coverage_per_frame(z, 2, scale).mean() < 0.93
    k = calibration.fit_multipliers(z / scale.reshape(1, -1, 1), (0.5, 0.9, 0.9545))
    for p, k_p in k.items():  # the p-interval is +- k_p sigma
        np.testing.assert_allclose(calibration.coverage_per_frame(z, 1.0, scale * k_p), p,
                                   atol=0.01)
    # Laplace: the 95.45% interval is ln(1 / 0.0455) / ln(1 / 0.3173) = 2.69 sd-equivalents.
    np.testing.assert_allclose(k[0.9545], math.log(1 / 0.0455) / math.log(1 / 0.3173),
                               rtol=0.03)


def test_roughness_of_observed_windows_by_hand():
    t = np.arange(5, dtype=np.float32)[None, :, None, None]
    steady = np.zeros((2, 5, 24, 3), np.float32)
    steady[0, :, :, 0] = 0.01 * t[0, :, :, 0]          # 0.6 m/s, no acceleration
    steady[1, :, 1, 0] = 0.01 * t[0, :, 0, 0] ** 2      # one joint accelerates
    r = uncertainty.input_roughness_per_s(steady, FPS)
    speed_1 = np.mean([0.01 * (2 * k + 1) for k in range(4)]) * FPS / 24
    accel_1 = 0.02 * FPS ** 2 / 24
    np.testing.assert_allclose(r, [(0.1 + 0) / (0.6 + 0.02),
                                   (0.1 + accel_1) / (speed_1 + 0.02)], rtol=1e-5)
    # The torch and numpy forms agree; fewer than 3 frames have no acceleration.
    np.testing.assert_allclose(uncertainty.input_roughness_per_s(torch.from_numpy(steady),
                                                                 FPS).numpy(), r, rtol=1e-6)
    with pytest.raises(ValueError, match='T_in >= 3'):
        uncertainty.input_roughness_per_s(steady[:, :2], FPS)


def test_roughness_exponent_recovers_a_power_law_and_levels_it():
    rng = np.random.default_rng(2)
    rough = np.exp(rng.uniform(np.log(5.0), np.log(50.0), size=3000))
    z = np.abs(rng.laplace(size=(3000, 2, 3))) * (rough ** 0.5)[:, None, None]
    gamma, reference = calibration.fit_roughness_exponent(z, rough)
    assert gamma == pytest.approx(0.5, abs=0.05)
    assert reference == pytest.approx(np.median(rough))
    errors, sigmas = z[..., None], np.ones((3000, 2, 3, 1))
    levels = (0.5, calibration.GAUSSIAN_1SD, 0.9)
    per_frame = calibration.fit_spread(errors, sigmas, rough, 'per_frame', levels)
    rough_fit = calibration.fit_spread(errors, sigmas, rough, 'roughness', levels)
    assert per_frame['exponent'] == 0.0 and rough_fit['exponent'] == pytest.approx(gamma)
    # Both hold every level on the whole set; only the roughness model holds it on the
    # roughest third, whose errors a per-frame scale cannot widen for.
    rough_third = rough > np.quantile(rough, 2 / 3)
    for fitted in (per_frame, rough_fit):
        whole = calibration.stated_coverage(errors, sigmas, rough, fitted)
        third = calibration.stated_coverage(errors[rough_third], sigmas[rough_third],
                                            rough[rough_third], fitted)
        for p in levels:
            assert whole[p].mean() == pytest.approx(p, abs=0.01)
            if fitted is per_frame:
                assert third[p].mean() < p - 0.05
            else:
                assert third[p].mean() == pytest.approx(p, abs=0.04)


def _held_out_group_coverage(errors, groups, multipliers, levels):
    """Return {p: mean over groups of p-interval coverage, each fitted without it}."""
    sigmas, rough = np.ones_like(errors), np.ones(len(errors))
    cover = {p: [] for p in levels}
    for group in np.unique(groups):
        held = groups == group
        fitted = calibration.fit_spread(errors[~held], sigmas[~held], rough[~held],
                                        'per_frame', levels, multipliers, groups[~held])
        for p, c in calibration.stated_coverage(errors[held], sigmas[held], rough[held],
                                                fitted).items():
            cover[p].append(c.mean())
    return {p: float(np.mean(c)) for p, c in cover.items()}


def test_out_of_group_multipliers_are_wider_and_cover_a_new_group():
    rng = np.random.default_rng(3)
    levels = (0.5, calibration.GAUSSIAN_1SD, 0.9, calibration.GAUSSIAN_2SD)
    scales = np.exp(np.linspace(-1.0, 1.0, 6))  # each group's errors have their own scale
    errors = np.concatenate([np.abs(rng.laplace(scale=s, size=(300, 2, 3, 1)))
                             for s in scales])
    groups = np.repeat([f'g{g}' for g in range(6)], 300)
    sigmas, rough = np.ones_like(errors), np.ones(len(errors))
    pooled = calibration.fit_spread(errors, sigmas, rough, 'per_frame', levels)
    out = calibration.fit_spread(errors, sigmas, rough, 'per_frame', levels,
                                 'out_of_group', groups)
    # Same sigma fit; k = 1 for 68.27% (its out-of-group quantile is in the scale).
    np.testing.assert_allclose(out['multipliers'][calibration.GAUSSIAN_1SD], 1.0)
    for p in (0.9, calibration.GAUSSIAN_2SD):  # the published intervals k * scale
        assert bool((out['multipliers'][p] * out['scale']
                     > pooled['multipliers'][p] * pooled['scale']).all())
    # A group not fitted on: pooled intervals fall short, out-of-group ones hold.
    short = _held_out_group_coverage(errors, groups, 'pooled', levels)
    held = _held_out_group_coverage(errors, groups, 'out_of_group', levels)
    for p in levels:
        assert held[p] == pytest.approx(p, abs=0.01)
    assert short[0.9] < 0.89 and short[calibration.GAUSSIAN_2SD] < 0.945


def test_equal_group_weights_keep_one_large_group_from_setting_the_multipliers():
    rng = np.random.default_rng(4)
    levels = (0.5, calibration.GAUSSIAN_1SD, 0.9)
    sizes = [1200] + [150] * 5  # the smallest errors in the largest group
    errors = np.concatenate([np.abs(rng.laplace(scale=s, size=(n, 2, 3, 1)))
                             for s, n in zip(np.exp(np.linspace(-1.0, 1.0, 6)), sizes)])
    groups = np.repeat([f'g{g}' for g in range(6)], sizes)
    by_window = _held_out_group_coverage(errors, groups, 'out_of_group', levels)
    by_group = _held_out_group_coverage(errors, groups, 'out_of_group_equal', levels)
    for p in levels:
        assert by_group[p] == pytest.approx(p, abs=0.02)
    assert by_window[calibration.GAUSSIAN_1SD] < 0.6
    with pytest.raises(ValueError, match='two or more groups'):
        calibration.fit_spread(errors, np.ones_like(errors), np.ones(len(errors)),
                               'per_frame', levels, 'out_of_group', np.zeros(len(errors)))


def test_calibrate_config_rejects_a_fit_on_the_test_split_and_unknown_models():
    with pytest.raises(ValueError, match='test split'):
        calibration.CalibrateConfig(fit_sources=('val', 'test'))
    with pytest.raises(ValueError, match='spread_model'):
        calibration.CalibrateConfig(spread_model='gaussian')
    with pytest.raises(ValueError, match='multipliers'):
        calibration.CalibrateConfig(multipliers='in_sample')
    assert calibration.CalibrateConfig().multipliers in calibration.MULTIPLIER_OPTIONS


def test_expmap_fit_windows_leave_out_copies_and_test_actions():
    root = shared_data()
    from motionte_ros.data.dataset import build_dataset, DataConfig
    from motionte_ros.config import from_dict
    data = {'data_root': str(root), 'stride_frames': 2}
    ds = build_dataset(from_dict(DataConfig, {**data, 'short_trials': 'keep'}, where='data'))
    test_actions = {labels.class_index(r.action) for r in ds.recordings if r.split == 'test'}
    w = calibration.expmap_windows(data)
    # walking (02_01, 05_01 are in it), running and jumping could be a test subject's.
    assert len(w) > 1000 and not set(np.unique(w.labels).tolist()) & test_actions
    assert set(np.unique(w.labels).tolist()) == {
        labels.class_index(a) for a in ('basketball', 'basketball_signal',
                                        'directing_traffic', 'soccer', 'washwindow')}


def test_calibration_is_stored_in_the_checkpoint_and_applied(tiny, windows, tmp_path):
    # Pooled multipliers: fitted on the windows scored, each level holds (below).
    config = calibration.CalibrateConfig(num_samples=(4, 16), windows_per_action=0,
                                         batch_size=32, num_threads=1, multipliers='pooled')
    out = tmp_path / 'calibrated.pt'
    halves = {'a': windows, 'b': windows}  # two fit sources: the transfer is reported too
    result = calibration.run(tiny, config, fit_windows=halves, test_windows=windows, fps=FPS,
                             output=out)
    for n in ('4', '16'):
        entry = result['by_samples'][n]
        # Fitted on the windows it is scored on (other dropout masks): each level holds.
        for stated in entry['stated'].values():
            assert stated['mean'] == pytest.approx(stated['level'], abs=0.03)
            assert stated['fit_mean'] == pytest.approx(stated['level'], abs=0.01)
        assert entry['stated']['0.6827']['multiplier'][80] == pytest.approx(1.0)
        assert 0.0 <= entry['raw']['1sd'][80] <= entry['raw']['2sd'][80] <= 1.0
        transfer = result['transfer'][n]
        assert set(transfer) == set(calibration.recipes()) and len(transfer) == 6
        for recipe in ('roughness/pooled', 'roughness/out_of_group'):
            assert set(transfer[recipe]) == {'a->b', 'b->a', 'held-out actions'}
            assert transfer[recipe]['held-out actions']['max_deviation'] >= 0.0
    selection = result['selection']
    assert set(selection['scores']) == set(calibration.recipes())
    best = min(s['mean_deviation'] for s in selection['scores'].values())
    assert selection['scores'][selection['recipe']]['mean_deviation'] <= best + 0.001
    loaded = checkpoint.load(out)
    stored = loaded.extra[uncertainty.CALIBRATION_KEY]
    assert stored['fitted_on'] == ['a', 'b'] and stored['spread_model'] == 'roughness'
    assert stored['multipliers'] == 'pooled'
    scale = uncertainty.spread_calibration(loaded.extra, 12).scale_per_frame  # N = 16's
    assert scale.tolist() == pytest.approx(stored['scale_per_frame']['16'])
    assert uncertainty.spread_calibration(checkpoint.load(tiny).extra, 8) is None
    k = uncertainty.interval_multipliers(loaded.extra, 12)
    assert sorted(k) == pytest.approx([0.5, calibration.GAUSSIAN_1SD, 0.9,
                                       calibration.GAUSSIAN_2SD], abs=1e-4)
    assert k[0.9].tolist() == pytest.approx(stored['interval_multipliers']['16']['0.9000'])
    assert bool((k[0.9] > k[0.5]).all())
    # At run time: sigma = s_t * spread / sqrt(3) * (r / r_ref) ** gamma, by hand.
    fitted = uncertainty.spread_calibration(loaded.extra, 12)
    gamma = stored['roughness']['exponent']['16']
    assert fitted.roughness_exponent == pytest.approx(gamma) and gamma != 0.0
    x = torch.from_numpy(windows.inputs[:3])
    torch.manual_seed(5)
    _, raw = uncertainty.mc_dropout_predict(loaded.model, x, 8)
    torch.manual_seed(5)
    _, sigma = uncertainty.calibrated_sigma(loaded.model, x, 8, fitted)
    r = uncertainty.input_roughness_per_s(windows.inputs[:3], FPS)
    factor = (r / stored['roughness']['reference_per_s']['16']) ** gamma
    expected = raw / math.sqrt(3) * scale[None, :, None] * torch.from_numpy(
        factor.astype(np.float32))[:, None, None]
    torch.testing.assert_close(sigma, expected)
    table = calibration.format_table(result)
    assert 'stated 95.4%' in table and 'roughness exponent' in table and 'a->b' in table


def test_a_model_observing_fewer_frames_runs_every_experiment_on_the_last_frames(
        windows, tmp_path):
    # The shipped model observes 10 frames; the experiments' windows hold 100.
    from motionte_ros.config import from_dict
    from motionte_ros.training.tiny import tiny_train_config
    from motionte_ros.training import train
    config = tiny_train_config(tmp_path / 'short.pt', synthetic_windows=128, epochs=1,
                               classifier_epochs=0)
    config['model_config'] = {**config['model_config'], 'input_frames': 10}
    short = train.run(from_dict(train.TrainConfig, config), progress=False).checkpoint_path
    model = checkpoint.load(short).model
    last = evaluate.for_windows(model, 100)
    x = torch.from_numpy(windows.inputs[:4])
    with torch.no_grad():
        torch.testing.assert_close(last(x), model(x[:, -10:]))
    reference = evaluate.score({'m': last}, windows, np.arange(len(windows)), FPS)
    limbs = missing_limbs.run([short], missing_limbs.LimbsConfig(
        limbs=('left_leg',), windows_per_action=0, num_threads=1), windows=windows, fps=FPS)
    assert limbs['models']['short']['intact']['average'] == pytest.approx(
        reference['m']['average'])
    tuned = finetune.run(short, finetune.FinetuneConfig(
        epochs=1, batch_size=16, windows_per_action=0, num_threads=1),
        train_windows=windows, test_windows=windows, fps=FPS)
    assert tuned['average']['before'] == pytest.approx(reference['m']['average'])
    features = classification.layer_features(model, windows.inputs[:4], ('bottleneck',))
    with torch.no_grad():
        expected = model.features(x[:, -10:])['bottleneck'].numpy()
    np.testing.assert_allclose(features['bottleneck'], expected, rtol=1e-5, atol=1e-6)
    errors_m, sigmas_m, rough = calibration.errors_and_sigmas(model, windows, np.arange(8), 4)
    assert errors_m.shape == (8, 100, 23, 3) and sigmas_m.shape == (8, 100, 23, 1)
    assert rough.shape == (8,) and np.isfinite(errors_m / sigmas_m).all()


# ---------------------------------------------------------------- pictures


def test_spike_triggered_average_by_hand():
    activity = np.array([[0.0], [1.0], [0.9], [0.5]])
    windows = np.arange(4, dtype=np.float64)[:, None, None, None] * np.ones((1, 2, 24, 3))
    sta, counts = pictures.spike_triggered_averages(activity, windows, 0.8, percentile=0.0)
    assert counts.tolist() == [2]
    np.testing.assert_allclose(sta[0], (1.0 * 1 + 0.9 * 2) / 1.9)


def test_pca_and_gpfa_reduce_to_three_dimensions():
    rng = np.random.default_rng(0)
    latent = rng.normal(size=(60, 3))
    features = latent @ rng.normal(size=(3, 8)) + 0.5
    projected, share = pictures.pca_3d(features)
    assert projected.shape == (60, 3) and share.sum() == pytest.approx(1.0)
    t = np.linspace(0, 4 * np.pi, 30)
    smooth = np.stack([np.sin(t), np.cos(t), np.sin(2 * t)], axis=1) @ rng.normal(size=(3, 6))
    seqs = [smooth + 0.05 * rng.normal(size=smooth.shape) for _ in range(2)]
    out = pictures.gpfa_3d(seqs, bin_width_ms=100.0, iterations=5)
    assert [o.shape for o in out] == [(30, 3), (30, 3)]
    assert np.all(np.isfinite(np.concatenate(out)))


def test_forecast_filmstrip_is_written(tmp_path):
    pose = skeleton.rest_pose_m()
    row = {'title': 'walking', 'past_m': np.repeat(pose[None], 10, 0),
           'truth_m': np.repeat(pose[None], 10, 0), 'prediction_m': np.repeat(pose[None], 10, 0)}
    path = pictures.plot_forecasts([row, row], FPS, 2, 3, tmp_path / 'f.png')
    assert path.is_file() and path.stat().st_size > 1000
    with pytest.raises(ValueError, match='no forecasts'):
        pictures.plot_forecasts([], FPS, 2, 3, tmp_path / 'g.png')


def test_represent_command_lists_its_experiments(capsys):
    assert represent_cli.main([]) == 2
    assert represent_cli.main(['--help']) == 0
    text = capsys.readouterr().out
    for name in ('classify', 'limbs', 'pictures', 'finetune', 'calibrate'):
        assert name in text


# ---------------------------------------------------------------- real data


def test_corpus_on_the_shared_data_has_every_action_and_no_copies():
    shared_data()
    recs, copies, fps = corpus.load_corpus()
    assert fps == FPS
    assert {r.action for r in recs} == set(labels.CLASS_NAMES)
    assert copies, 'the exp-map walks are copies of CMU trials'
    names = [r.name for r in recs]
    assert not set(copies) & set(names) and len(set(names)) == len(names)
    train, heldout = corpus.split_recordings(recs, 0.25, seed=0)
    assert not set(train) & set(heldout) and len(train) + len(heldout) == len(recs)
    assert math.isclose(len(heldout) / len(recs), 0.25, abs_tol=0.1)
