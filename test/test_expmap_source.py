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

"""The exp-map benchmark's train files as an opt-in source, and the proof of their exclusion."""

from pathlib import Path
import shutil
from types import SimpleNamespace

from motionte_ros.data import cli
from motionte_ros.data import copies
from motionte_ros.data.dataset import build_dataset, DataConfig, EXPMAP_SUBJECT
import numpy as np
import pytest
from test_data_windows import _shared_data_root

FIXTURES = Path(__file__).resolve().parent / 'fixtures'
HEADER = '"Subject","Trial #","Motion Description","framerate","Frames 60fps","Status"\n'


def _write_list(path, rows):
    path.write_text(HEADER + ''.join(f'{s},{t},"{d}",120,{n},\n' for s, t, d, n in rows))


def _recording(frames, seed, noise_m=0.0):
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None, None] / 60.0
    motion = 0.2 * np.sin(2 * np.pi * 1.1 * t + rng.uniform(0, 6, size=(1, 24, 3)))
    motion += noise_m * np.random.default_rng(seed + 100).normal(size=motion.shape)
    return SimpleNamespace(positions_m=motion - motion.mean(axis=0))


# ------------------------------------------------------------------ pure rules


def test_copy_rule_on_synthetic_recordings():
    a = _recording(200, 0)
    assert copies.is_copy(a, SimpleNamespace(positions_m=a.positions_m + 0.003))
    assert copies.is_copy(a, _recording(201, 0, noise_m=0.005))     # resampling: +-2 frames
    assert not copies.is_copy(a, _recording(203, 0))                # 3 frames longer
    assert not copies.is_copy(a, _recording(200, 1))                # another motion
    assert not copies.is_copy(a, SimpleNamespace(positions_m=np.roll(a.positions_m, 15, 0)))


def test_candidate_rule_on_a_made_up_trial_list(tmp_path):
    _write_list(tmp_path / 'list.csv', [('2', '1', 'walk', 171), ('7', '4', 'walk', 173),
                                        ('5', '3', 'run/jog', 176), ('35', '5', 'walk', ''),
                                        ('35', '6', 'walk', ''), ('9', '1', 'run', '')])
    trials = copies.read_trial_lengths(tmp_path / 'list.csv')
    assert [t.name for t in trials][:2] == ['02_01', '07_04']
    assert trials[3].frames_60hz is None and trials[3].action == 'walking'
    # 343 frames at 120 Hz: 171 at 60 Hz; within 2 frames; a trial with no count is a
    # candidate for a file of its action unless the data holds it (compared by pose).
    names = [t.name for t in copies.length_candidates(343, 'walking', trials, {('35', '06')})]
    assert names == ['02_01', '07_04', '35_05']
    held_out = {'02', '35'}
    decision, reason = copies.expmap_decision(
        [], copies.length_candidates(343, 'walking', trials), held_out)
    assert decision == 'excluded' and '02_01, 35_05, 35_06' in reason
    # Only train subjects' trials have the length: kept.
    only_train = copies.length_candidates(350, 'soccer', trials)
    assert [t.name for t in only_train] == ['07_04', '05_03']
    assert copies.expmap_decision([], only_train, held_out)[0] == 'kept'
    assert copies.expmap_decision([], [], held_out)[0] == 'kept'
    # A copy decides before any length: of a held-out trial excluded, else a duplicate.
    assert copies.expmap_decision([('cmu/02_01', '02')], only_train, held_out) == (
        'excluded', 'copy of cmu/02_01 (held-out subject)')
    assert copies.expmap_decision([('cmu/07_04', '07')], [], held_out) == (
        'duplicate', 'copy of cmu/07_04')


# ------------------------------------------------------------- on the fixtures


def _data_with_expmap(tmp_path, rows):
    root = tmp_path / 'data'
    if not root.exists():
        shutil.copytree(FIXTURES / 'cmu', root / 'cmu')
    folder = root / 'cmu' / 'expmap_convseq2seq' / 'train' / 'walking'
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(FIXTURES / 'expmap' / 'test' / 'walking' / 'walking_1.txt', folder)
    _write_list(root / 'cmu' / copies.TRIAL_DESCRIPTIONS_FILE, rows)
    return root


def _config(tmp_path, root, **changes):
    values = {'data_root': str(root), 'cache_dir': str(tmp_path / 'cache'), 'fps': 60.0,
              'input_frames': 20, 'output_frames': 10, 'stride_frames': 5,
              'val_subjects': ('35',), 'test_subjects': ()}
    return DataConfig(**{**values, **changes})


def test_expmap_files_are_opt_in_decided_and_fingerprinted(tmp_path):
    plain = build_dataset(_config(tmp_path, FIXTURES))
    # The fixture file has 60 frames at 120 Hz (30 at 60 Hz); 35 is a val subject.
    root = _data_with_expmap(tmp_path, [('35', '9', 'run/jog', 30), ('8', '1', 'walk', 31)])
    off = build_dataset(_config(tmp_path, root))
    assert off.fingerprint == plain.fingerprint      # extra files change nothing when off
    assert 'expmap_decisions' not in off.summary()
    config = _config(tmp_path, root, formats=('amc', 'bvh', 'expmap'))
    excluded = build_dataset(config)
    assert excluded.fingerprint != off.fingerprint
    [decision] = excluded.summary()['expmap_decisions']
    assert decision['file'] == 'expmap_convseq2seq/train/walking/walking_1.txt'
    assert decision['frames_120hz'] == 60 and decision['copy_of'] == []
    assert decision['decision'] == 'excluded' and '35_09' in decision['reason']
    assert [r.name for r in excluded.recordings] == [r.name for r in plain.recordings]
    # With only a train subject's trial of that length the file trains.
    _data_with_expmap(tmp_path, [('8', '1', 'walk', 31)])
    kept = build_dataset(config)
    assert kept.fingerprint != excluded.fingerprint  # the trial list is hashed
    assert kept.summary()['expmap_decisions'][0]['decision'] == 'kept'
    [new] = [r for r in kept.recordings if r.subject == EXPMAP_SUBJECT]
    assert new.name == 'cmu_expmap/train/walking_1' and new.split == 'train'
    assert new.action == 'walking' and new.num_frames == 30
    assert build_dataset(config).meta['expmap_decisions'] == kept.meta['expmap_decisions']
    with pytest.raises(ValueError, match='at least one of'):
        _config(tmp_path, root, formats=('expmap',))
    (root / 'cmu' / copies.TRIAL_DESCRIPTIONS_FILE).unlink()
    with pytest.raises(FileNotFoundError, match="no CMU trial list .* drop 'expmap'"):
        build_dataset(config)


def test_motionte_data_prints_the_decisions(tmp_path, capsys):
    root = _data_with_expmap(tmp_path, [('35', '9', 'run/jog', 31)])
    yaml = tmp_path / 'data.yaml'
    yaml.write_text(f'data_root: {root}\ncache_dir: {tmp_path / "cache"}\n'
                    'input_frames: 20\noutput_frames: 10\nval_subjects: ["35"]\n'
                    'test_subjects: []\n')
    assert cli.main(['show', '--config', str(yaml)]) == 0
    assert 'exp-map' not in capsys.readouterr().out
    assert cli.main(['show', '--config', str(yaml), '--formats', 'amc', 'bvh', 'expmap']) == 0
    out = capsys.readouterr().out
    assert '| walking_1 | 60 | excluded | length candidate 35_09 of a held-out subject |' in out
    assert 'kept 0 of 1 exp-map train files' in out
    assert cli.main(['show', '--config', str(yaml), '--formats', 'c3d']) == 2


# ------------------------------------------------------------ on the shared data


def test_no_kept_file_is_a_held_out_trial_on_the_shared_data(tmp_path):
    root = _shared_data_root()
    config = DataConfig(data_root=str(root), cache_dir=str(tmp_path),
                        formats=('amc', 'bvh', 'expmap'))
    ds = build_dataset(config)
    decisions = {d['name'].split('/')[-1]: d for d in ds.summary()['expmap_decisions']}
    assert len(decisions) == 32
    held_out = set(config.val_subjects) | set(config.test_subjects)
    subject = (lambda trial: trial.split('/')[-1].split('_')[0])
    listed = {t.name: t for t in copies.read_trial_lengths(
        root / 'cmu' / copies.TRIAL_DESCRIPTIONS_FILE)}
    for d in decisions.values():
        held = [t for t in d['copy_of'] + d['candidates'] if subject(t) in held_out]
        assert (d['decision'] == 'excluded') == bool(held), d
        assert d['decision'] != 'kept' or not d['copy_of'], d
        # The trial list's 60 Hz count is the copy's 120 Hz count halved, or one less.
        for name in d['copy_of']:
            count = listed[name.split('/')[-1]].frames_60hz
            assert count is None or 0 <= d['frames_120hz'] // 2 - count <= 1, (d, count)
    # walking_1 is 02_01 (a test subject), running_1 35_17 (a val subject).
    assert decisions['walking_1']['reason'] == 'copy of cmu/02_01 (held-out subject)'
    assert decisions['running_1']['copy_of'] == ['cmu/35_17']
    kept = {n for n, d in decisions.items() if d['decision'] == 'kept'}
    trained = {r.name.split('/')[-1] for r in ds.recordings if r.subject == EXPMAP_SUBJECT}
    trained |= {d['name'].split('/')[-1] for d in ds.meta['dropped']
                if d['subject'] == EXPMAP_SUBJECT}
    assert kept and trained == kept
    assert all(r.split == 'train' for r in ds.recordings if r.subject == EXPMAP_SUBJECT)
    # Off, the data fingerprint is the one the shipped checkpoint records.
    import torch
    shipped = torch.load(Path(__file__).resolve().parents[1] / 'models' / 'h_te_cmu.pt',
                         weights_only=True, map_location='cpu')
    data = {**shipped['train_config']['data'], 'data_root': str(root),
            'cache_dir': str(tmp_path)}
    from motionte_ros.config import from_dict
    fingerprint = build_dataset(from_dict(DataConfig, data, where='data')).fingerprint
    assert fingerprint == shipped['data_fingerprint']
