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

"""Window pairs, subject splits, deduplication, the cache and `motionte data`."""

import json
import os
from pathlib import Path
import shutil

from hypothesis import given, settings
from hypothesis import strategies as st
from motionte_ros.data import cli
from motionte_ros.data import labels
from motionte_ros.data import preprocess
from motionte_ros.data.dataset import build_dataset, DataConfig
from motionte_ros.data.readers import read_recording
from motionte_ros.data.windows import make_window_set, window_starts
import numpy as np
import pytest

FIXTURES = Path(__file__).resolve().parent / 'fixtures'


def test_window_starts_hand_checked():
    np.testing.assert_array_equal(window_starts(10, 3, 2, 2), [0, 2, 4])
    np.testing.assert_array_equal(window_starts(5, 3, 2, 1), [0])
    assert window_starts(4, 3, 2, 1).size == 0
    np.testing.assert_array_equal(window_starts(200, 100, 100, 10), [0])
    np.testing.assert_array_equal(window_starts(215, 100, 100, 10), [0, 10])


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 400), st.integers(1, 120), st.integers(1, 120), st.integers(1, 50))
def test_window_starts_fit_and_are_maximal(num_frames, inp, out, stride):
    starts = window_starts(num_frames, inp, out, stride)
    assert np.all(starts + inp + out <= num_frames)
    np.testing.assert_array_equal(np.diff(starts), stride)
    expected = 0 if num_frames < inp + out else (num_frames - inp - out) // stride + 1
    assert starts.size == expected


def test_window_set_contents_on_a_tiny_recording():
    # Two recordings of 7 and 5 frames; frame value = global frame number.
    frames = np.arange(12, dtype=np.float32)[:, None, None] * np.ones((1, 2, 3), np.float32)
    ws = make_window_set(frames, [0, 7], [7, 5], [3, -1], [0, 1], input_frames=2,
                         output_frames=2, stride_frames=2)
    # Recording 0: starts 0, 2 (4 + 4 > 7); recording 1: start 0 only.
    np.testing.assert_array_equal(ws.recording_index, [0, 0, 1])
    np.testing.assert_array_equal(ws.start_frame, [0, 2, 0])
    np.testing.assert_array_equal(ws.labels, [3, 3, -1])
    assert ws.inputs.shape == (3, 2, 2, 3) and ws.targets.shape == (3, 2, 2, 3)
    assert ws.inputs.dtype == np.float32
    np.testing.assert_array_equal(ws.inputs[:, :, 0, 0], [[0, 1], [2, 3], [7, 8]])
    np.testing.assert_array_equal(ws.targets[:, :, 0, 0], [[2, 3], [4, 5], [9, 10]])
    inputs, targets = ws.gather([2])
    np.testing.assert_array_equal(inputs[0, :, 1, 2], [7, 8])
    np.testing.assert_array_equal(targets[0, :, 1, 2], [9, 10])


def test_target_roots_give_the_output_part_of_the_pelvis_trajectory():
    # Roots = frame number along X; target roots = 100 + frame number (another pelvis).
    frames = np.arange(12, dtype=np.float32)[:, None, None] * np.ones((1, 2, 3), np.float32)
    roots = np.arange(12.0)[:, None] * np.array([1.0, 0.0, 0.0])
    means = np.zeros((2, 2, 3))
    ws = make_window_set(frames, [0, 7], [7, 5], [3, -1], [0, 1], 2, 2, 2,
                         target_frames=frames + 50, roots_m=roots, mean_poses_m=means,
                         target_roots_m=roots + 100)
    roots_in, roots_out = ws.gather_roots([1, 2])
    assert roots_in.dtype == roots_out.dtype == np.float64
    np.testing.assert_array_equal(roots_in[:, :, 0], [[2, 3], [7, 8]])         # observed
    np.testing.assert_array_equal(roots_out[:, :, 0], [[104, 105], [109, 110]])  # targets'
    same = make_window_set(frames, [0, 7], [7, 5], [3, -1], [0, 1], 2, 2, 2, roots_m=roots,
                           mean_poses_m=means)
    assert same.target_roots_m is same.roots_m                      # default: one trajectory
    np.testing.assert_array_equal(same.gather_roots([1])[1][0, :, 0], [4, 5])
    with pytest.raises(ValueError, match='5 target root positions for 12 frames'):
        make_window_set(frames, [0, 7], [7, 5], [3, -1], [0, 1], 2, 2, 2, roots_m=roots,
                        mean_poses_m=means, target_roots_m=roots[:5])
    with pytest.raises(ValueError, match='target_roots_m needs roots_m'):
        make_window_set(frames, [0, 7], [7, 5], [3, -1], [0, 1], 2, 2, 2,
                        target_roots_m=roots)
    warped = make_window_set(frames, [0, 7], [7, 5], [3, -1], [0, 1], 2, 2, 2, roots_m=roots,
                             mean_poses_m=means, target_roots_m=roots + 100)
    with pytest.raises(AssertionError, match='one root array'):
        warped.gather_time_warped([0], np.ones(1))


def test_time_warped_windows_resample_each_window_and_stay_in_their_recording():
    frames = np.arange(12, dtype=np.float32)[:, None, None] * np.ones((1, 2, 3), np.float32)
    ws = make_window_set(frames, [0, 7], [7, 5], [3, -1], [0, 1], input_frames=2,
                         output_frames=2, stride_frames=2)
    plain = ws.gather([0, 1, 2])
    same = ws.gather_time_warped([0, 1, 2], np.ones(3))
    np.testing.assert_array_equal(plain[0], same[0])
    np.testing.assert_array_equal(plain[1], same[1])
    x, y = ws.gather_time_warped([0, 0, 2], np.array([0.5, 2.0, 1.5]))
    np.testing.assert_allclose(x[0, :, 0, 0], [0.0, 0.5])   # half speed: between frames
    np.testing.assert_allclose(y[0, :, 0, 0], [1.0, 1.5])
    np.testing.assert_allclose(x[1, :, 0, 0], [0.0, 2.0])   # 2x: every other frame
    np.testing.assert_allclose(y[1, :, 1, 2], [4.0, 6.0])
    # Recording 1 (frames 7..11) from its start: 1.5x would need frame 11.5, so the
    # speed is lowered to 4 / 3 and the window ends on the recording's last frame.
    np.testing.assert_allclose(np.concatenate([x[2], y[2]])[:, 0, 0],
                               7.0 + np.arange(4) * 4.0 / 3.0, rtol=1e-6)


def _fixture_config(tmp_path, **changes):
    values = {'data_root': str(FIXTURES), 'cache_dir': str(tmp_path / 'cache'), 'fps': 60.0,
              'input_frames': 20, 'output_frames': 10, 'stride_frames': 5,
              'val_subjects': ('35',), 'test_subjects': ()}
    values.update(changes)
    return DataConfig(**values)


def test_dataset_on_fixtures(tmp_path):
    config = _fixture_config(tmp_path)
    ds = build_dataset(config)
    # 07_03 exists as AMC and BVH (same length): one copy, the AMC.
    assert [r.name for r in ds.recordings] == ['cmu/07_03', 'cmu/35_17']
    assert ds.meta['duplicates_skipped'] == ['bvh/07/07_03.bvh']
    walk, run = ds.recordings
    assert walk.split == 'train' and run.split == 'val'
    assert walk.source.endswith('07_03.amc')
    assert walk.num_frames == 60 and run.num_frames == 30  # 120 Hz halved
    assert walk.positions_m.dtype == np.float32 and walk.positions_m.shape == (60, 24, 3)
    np.testing.assert_allclose(walk.positions_m.mean(axis=0), 0.0, atol=1e-6)
    # Undoing the normalisation gives the resampled recording back.
    raw = read_recording(FIXTURES / 'cmu' / 'asfamc' / '07' / '07_03.amc')
    np.testing.assert_allclose(walk.absolute_positions_m(),
                               preprocess.resample(raw.positions_m, 120.0, 60.0), atol=1e-5)

    train = ds.windows('train')
    assert len(train) == 7  # starts 0, 5, ..., 30 in 60 frames
    np.testing.assert_array_equal(train.start_frame, np.arange(0, 31, 5))
    assert set(train.labels.tolist()) == {labels.class_index('walking')}
    np.testing.assert_array_equal(train.inputs[3], walk.positions_m[15:35])
    np.testing.assert_array_equal(train.targets[3], walk.positions_m[35:45])
    val = ds.windows('val')
    assert len(val) == 1 and val.labels[0] == labels.class_index('running')
    assert len(ds.windows('test')) == 0

    summary = ds.summary()
    assert summary['splits']['train']['recordings'] == 1
    assert summary['splits']['val']['frames'] == 30
    assert summary['splits']['train']['hours'] == pytest.approx(60 / 60 / 3600)
    assert summary['splits']['val']['actions'] == {'running': 1}


def test_cache_is_reused_and_keyed_by_the_config(tmp_path):
    config = _fixture_config(tmp_path)
    first = build_dataset(config)
    folders = list((tmp_path / 'cache').iterdir())
    assert len(folders) == 1 and (folders[0] / 'meta.json').is_file()
    again = build_dataset(config)
    assert again.fingerprint == first.fingerprint
    assert isinstance(again.frames, np.memmap)  # loaded, not rebuilt
    np.testing.assert_array_equal(again.windows('train').inputs, first.windows('train').inputs)
    other = build_dataset(_fixture_config(tmp_path, stride_frames=3))
    assert other.fingerprint != first.fingerprint
    assert len(list((tmp_path / 'cache').iterdir())) == 2


def _copied_data(tmp_path, name='data'):
    """Copy the CMU fixtures to tmp_path/name/cmu and return the data root."""
    root = tmp_path / name
    shutil.copytree(FIXTURES / 'cmu', root / 'cmu')
    return root


def _edit_index(root, file, column, value):
    """Set one cell of a copied INDEX.tsv."""
    index = root / 'cmu' / 'INDEX.tsv'
    lines = index.read_text().splitlines()
    header = lines[0].split('\t')
    for i, line in enumerate(lines[1:], start=1):
        cells = line.split('\t')
        if cells[0] == file:
            cells[header.index(column)] = value
            lines[i] = '\t'.join(cells)
    index.write_text('\n'.join(lines) + '\n')


def test_an_edited_fps_in_the_index_rebuilds(tmp_path):
    root = _copied_data(tmp_path)
    config = _fixture_config(tmp_path, data_root=str(root))
    first = build_dataset(config)
    assert first.recordings[0].num_frames == 60  # 120 frames at 120 Hz, resampled to 60
    _edit_index(root, 'asfamc/07/07_03.amc', 'fps', '60')
    again = build_dataset(config)
    assert again.fingerprint != first.fingerprint
    assert not isinstance(again.frames, np.memmap)  # rebuilt, not loaded
    assert again.recordings[0].num_frames == 120  # now read as 60 Hz: no resampling
    assert len(list((tmp_path / 'cache').iterdir())) == 2


def test_an_edited_description_or_file_rebuilds(tmp_path):
    root = _copied_data(tmp_path)
    config = _fixture_config(tmp_path, data_root=str(root))
    first = build_dataset(config)
    _edit_index(root, 'asfamc/07/07_03.amc', 'description', 'jump')
    relabelled = build_dataset(config)
    assert relabelled.fingerprint != first.fingerprint
    assert relabelled.recordings[0].action == 'jumping'
    # A column that changes neither windows nor labels still counts: the row is hashed.
    _edit_index(root, 'asfamc/07/07_03.amc', 'notes', 'checked')
    noted = build_dataset(config)
    assert noted.fingerprint not in (first.fingerprint, relabelled.fingerprint)
    # One changed byte in a file read (the skeleton) changes it too.
    asf = root / 'cmu' / 'asfamc' / '07' / '07.asf'
    asf.write_bytes(asf.read_bytes().replace(b'length 0.45', b'length 0.46', 1))
    assert build_dataset(config).fingerprint != noted.fingerprint


def test_the_fingerprint_is_the_same_for_a_copy_and_ignores_mtimes(tmp_path):
    config = _fixture_config(tmp_path)
    first = build_dataset(config, use_cache=False)
    copy = _copied_data(tmp_path, 'elsewhere')
    for path in (copy / 'cmu').rglob('*'):
        os.utime(path, (1e9, 1e9))
    moved = build_dataset(_fixture_config(tmp_path, data_root=str(copy)), use_cache=False)
    assert moved.fingerprint == first.fingerprint


def test_short_trial_policies(tmp_path):
    dropped = build_dataset(_fixture_config(tmp_path, output_frames=40))
    assert [r.name for r in dropped.recordings] == ['cmu/07_03']
    summary = dropped.summary()['splits']['val']
    assert summary['dropped_short'] == {'recordings': 1, 'frames': 30, 'names': ['cmu/35_17']}

    kept = build_dataset(_fixture_config(tmp_path, output_frames=40, min_output_frames=5,
                                         short_trials='shorter_output'))
    assert [r.name for r in kept.recordings] == ['cmu/07_03', 'cmu/35_17']
    assert len(kept.windows('val')) == 0  # too short for 20 + 40 frames
    shorter = kept.windows('val', output_frames=10)
    assert len(shorter) == 1 and shorter.targets.shape == (1, 10, 24, 3)
    assert kept.summary()['splits']['val']['short_kept']['names'] == ['cmu/35_17']
    with pytest.raises(ValueError, match='short_trials'):
        DataConfig(short_trials='pad')
    with pytest.raises(ValueError, match='both val and test'):
        DataConfig(val_subjects=('07',), test_subjects=('07',))


def test_cli_build_and_show(tmp_path, capsys):
    config = tmp_path / 'data.yaml'
    config.write_text(f'data_root: {FIXTURES}\ncache_dir: {tmp_path / "cache"}\n'
                      'input_frames: 20\noutput_frames: 10\nval_subjects: ["35"]\n'
                      'test_subjects: []\n')
    assert cli.main(['build', '--config', str(config), '--json', str(tmp_path / 's.json')]) == 0
    out = capsys.readouterr().out
    assert 'train' in out and 'walking' in out
    summary = json.loads((tmp_path / 's.json').read_text())
    assert summary['splits']['train']['recordings'] == 1
    png = tmp_path / 'clip.png'
    assert cli.main(['show', '--config', str(config), '--png', str(png),
                     '--clip', 'cmu/07_03']) == 0
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert cli.main(['show', '--config', str(config), '--png', str(png),
                     '--clip', 'cmu/99_99']) == 2


def _shared_data_root():
    root = Path(os.environ.get('MOTIONTE_DATA')
                or Path(__file__).resolve().parents[1].parent / 'shared' / 'data')
    if not (root / 'cmu' / 'INDEX.tsv').is_file():
        pytest.skip(f'shared CMU data not found under {root}')
    return root


def test_default_splits_on_the_shared_data(tmp_path):
    config = DataConfig(data_root=str(_shared_data_root()), cache_dir=str(tmp_path))
    ds = build_dataset(config)
    splits_of = {}
    for r in ds.recordings:
        splits_of.setdefault(r.subject, set()).add(r.split)
    for d in ds.meta['dropped']:
        splits_of.setdefault(d['name'][4:].split('_')[0], set()).add(d['split'])
    assert all(len(s) == 1 for s in splits_of.values()), splits_of
    assert len({r.name for r in ds.recordings}) == len(ds.recordings)  # deduplicated
    assert len(ds.meta['duplicates_skipped']) == 27
    test_actions = {r.action for r in ds.recordings if r.split == 'test'}
    test_actions |= {d['action'] for d in ds.meta['dropped'] if d['split'] == 'test'}
    assert {'walking', 'running', 'jumping', 'dancing'} <= test_actions
    # The everyday evaluation set's unseen 'other' trials (02: punch, scoop, swords, wash).
    test_other = {r.name for r in ds.recordings if r.split == 'test' and r.action == 'other'}
    assert len(test_other) >= 5, test_other
    # Validation holds varied motion (01's playground and 35's walks), not one action.
    val_windows = ds.windows('val')
    assert len(set(val_windows.labels.tolist())) >= 3
    assert {r.subject for r in ds.recordings if r.split == 'val'} == {'01', '35'}
    frames = {s: sum(r.num_frames for r in ds.recordings if r.split == s)
              + sum(d['frames'] for d in ds.meta['dropped'] if d['split'] == s)
              for s in ('train', 'val', 'test')}
    total = sum(frames.values())
    assert 0.15 <= frames['test'] / total <= 0.25  # 15,293 of 70,471 frames (21.7 %)
    assert frames['train'] / total >= 0.25         # 22,138 frames (31.4 %)
    train = ds.windows('train')
    assert train.inputs.shape[1:] == (100, 24, 3) and train.targets.shape[1:] == (100, 24, 3)
    assert len(train) > 1000


def _add_index_row(root, file, subject, trial, description, fmt, fps, notes):
    index = root / 'cmu' / 'INDEX.tsv'
    header = index.read_text().splitlines()[0].split('\t')
    row = {'file': file, 'subject': subject, 'trial': trial, 'frames': '39',
           'description': description, 'format': fmt, 'fps': fps, 'valid': 'True',
           'notes': notes}
    with index.open('a') as f:
        f.write('\t'.join(row.get(c, '') for c in header) + '\n')


def test_daz_and_deepmimic_trials_are_read_and_cross_checks_never_are(tmp_path):
    root = _copied_data(tmp_path)
    clip = FIXTURES / 'deepmimic' / 'humanoid3d_walk.txt'
    for subject, trial, notes in (('13', '01', ''),
                                  ('02', '01', 'CROSS-CHECK ONLY: the same CMU trial is in '
                                               'shared asfamc/ or bvh/')):
        path = root / 'cmu' / 'deepmimic' / subject / f'{subject}_{trial}.txt'
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(clip, path)
        _add_index_row(root, f'deepmimic/{subject}/{subject}_{trial}.txt', subject, trial,
                       'forward jump', 'deepmimic_json', '30 (keyframe duration 1/30 s)', notes)
    config = _fixture_config(tmp_path, data_root=str(root), short_trials='keep',
                             formats=('amc', 'bvh', 'bvh_daz', 'deepmimic'))
    ds = build_dataset(config)
    by_name = {r.name: r for r in ds.recordings}
    assert set(by_name) == {'cmu/07_03', 'cmu/35_17', 'cmu/60_01', 'cmu/13_01'}
    assert by_name['cmu/60_01'].action == 'dancing' and by_name['cmu/60_01'].num_frames == 20
    assert by_name['cmu/13_01'].subject == '13' and by_name['cmu/13_01'].action == 'jumping'
    assert by_name['cmu/13_01'].source.endswith('deepmimic/13/13_01.txt')
    # The default formats read neither; a format outside INDEX_FORMATS is refused.
    plain = build_dataset(_fixture_config(tmp_path, data_root=str(root), short_trials='keep'))
    assert {r.name for r in plain.recordings} == {'cmu/07_03', 'cmu/35_17'}
    with pytest.raises(ValueError, match='formats must be some of'):
        _fixture_config(tmp_path, formats=('c3d',))


def test_the_new_shared_cmu_folders_are_read_without_their_cross_checks():
    from motionte_ros.data import cmu_index
    from motionte_ros.data.dataset import select_sources
    root = _shared_data_root()
    entries = cmu_index.load_index(root / 'cmu' / 'INDEX.tsv').values()
    deepmimic = [e for e in entries if e.file_format == 'deepmimic_json']
    assert len(deepmimic) == 67 and sum(e.cross_check for e in deepmimic) == 17
    assert sum(e.cross_check for e in entries) == 17
    assert len([e for e in entries if e.file_format == 'bvh_daz']) == 35
    sources, _ = select_sources(DataConfig(data_root=str(root), formats=(
        'amc', 'bvh', 'bvh_daz', 'deepmimic')))
    by_format = {}
    for s in sources:
        by_format.setdefault(s.fmt, []).append(s)
    assert len(by_format['bvh_daz']) == 35 and len(by_format['deepmimic']) == 50
    assert len(by_format['amc']) + len(by_format['bvh']) == 128
    assert not {(s.subject, s.trial) for s in by_format['deepmimic']} & {
        (e.subject, e.trial) for e in deepmimic if e.cross_check}
    assert {s.subject for s in by_format['bvh_daz']} == {'60', '61', '94'}
    assert {'06', '11', '13', '43', '85', '127', '139', '140'} <= {
        s.subject for s in by_format['deepmimic']}
