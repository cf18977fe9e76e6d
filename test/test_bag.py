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

"""Skeleton bags (mcap and sqlite3) written and read with rosbags, and `motionte bag`."""

from pathlib import Path

from motionte_ros import cli
from motionte_ros.data.readers import read_recording
from motionte_ros.tools import bag
from motionte_ros.tools.replay import SkeletonSample
import numpy as np
import pytest

pytest.importorskip('rosbags')

REPO = Path(__file__).resolve().parents[1]
CLIP = REPO / 'recordings' / '07_05.amc'


def _samples(rng, count=5):
    names = ('a', 'b', 'c')
    return [SkeletonSample(stamp_ns=1_765_000_000_000_000_000 + k * 8_333_333, frame_id='map',
                           body_id=f'person_{k % 2}', joint_names=names,
                           positions_m=rng.normal(size=(3, 3)),
                           confidence=rng.uniform(size=3).astype(np.float32) if k % 2 else None)
            for k in range(count)]


def _assert_same(got, expected):
    assert len(got) == len(expected)
    for g, e in zip(got, expected):
        assert (g.stamp_ns, g.frame_id, g.body_id, g.joint_names) == \
            (e.stamp_ns, e.frame_id, e.body_id, e.joint_names)
        np.testing.assert_array_equal(g.positions_m, e.positions_m)
        if e.confidence is None:
            assert g.confidence is None
        else:
            np.testing.assert_array_equal(g.confidence, e.confidence)


@pytest.mark.parametrize('fmt', bag.FORMATS)
def test_samples_round_trip_value_for_value(tmp_path, fmt):
    samples = _samples(np.random.default_rng(1))
    out = tmp_path / 'bag'
    assert bag.write_skeleton_bag(out, samples, fmt, topic='/people') == len(samples)
    assert bag.is_bag(out)
    _assert_same(bag.read_skeleton_bag(out), samples)
    storage = next(out.glob('*.mcap' if fmt == 'mcap' else '*.db3'))
    _assert_same(bag.read_skeleton_bag(storage, topic='/people'), samples)
    with pytest.raises(ValueError, match='no motionte_ros/msg/Skeleton messages on /other'):
        bag.read_skeleton_bag(out, topic='/other')
    with pytest.raises(FileExistsError):
        bag.write_skeleton_bag(out, samples, fmt)


def test_export_writes_every_frame_of_a_recording_at_its_own_times(tmp_path, capsys):
    out = tmp_path / 'walk'
    assert cli.main(['bag', 'export', str(CLIP), '--out', str(out), '--format', 'sqlite3',
                     '--body-id', 'w', '--start-s', '2']) == 0
    assert 'wrote 517 Skeleton messages' in capsys.readouterr().out
    recording = read_recording(CLIP)
    samples = bag.read_skeleton_bag(out)
    assert len(samples) == recording.num_frames == 517
    stamps = np.array([s.stamp_ns for s in samples])
    np.testing.assert_array_equal(stamps, 2_000_000_000 + np.round(
        np.arange(517) * 1e9 / 120).astype(np.int64))
    np.testing.assert_array_equal(np.stack([s.positions_m for s in samples]),
                                  recording.positions_m)
    assert {s.body_id for s in samples} == {'w'} and samples[0].frame_id == 'world'
    assert cli.main(['bag', 'info', str(out)]) == 0
    assert '517' in capsys.readouterr().out


def test_export_of_a_file_outside_the_index_takes_fps_and_asf(tmp_path, capsys):
    fixtures = REPO / 'test' / 'fixtures' / 'cmu' / 'asfamc' / '07'
    amc = tmp_path / '16_15.amc'
    amc.write_bytes((fixtures / '07_03.amc').read_bytes())
    asf = tmp_path / 'subject.asf'
    asf.write_bytes((fixtures / '07.asf').read_bytes())
    out = tmp_path / 'run'
    assert cli.main(['bag', 'export', str(amc), '--asf', str(asf), '--fps', '60',
                     '--publish-fps', '30', '--out', str(out)]) == 0
    printed = capsys.readouterr().out
    assert 'frame rate 60 Hz from --fps 60' in printed
    stamps = np.array([s.stamp_ns for s in bag.read_skeleton_bag(out)])
    # 120 frames at 60 Hz are 2 s; resampled to 30 Hz: 60 frames, 33.3 ms apart.
    assert len(stamps) == 60
    np.testing.assert_allclose(np.diff(stamps), 1e9 / 30, atol=1)
    assert cli.main(['bag', 'export', str(amc), '--out', str(tmp_path / 'x')]) == 2
    assert capsys.readouterr().err.strip().endswith('pass --asf')


def test_bad_inputs_fail_with_a_message(tmp_path, capsys):
    assert bag.main(['export', str(tmp_path / 'none.bvh'), '--out', str(tmp_path / 'x')]) == 2
    assert 'motionte bag:' in capsys.readouterr().err
    with pytest.raises(ValueError, match='not a rosbag2 folder'):
        bag.read_skeleton_bag(tmp_path)
    with pytest.raises(ValueError, match='unknown bag format'):
        bag.write_skeleton_bag(tmp_path / 'y', [], 'zip')


def test_the_fallback_definition_has_the_fields_of_the_msg_file():
    text = (REPO / 'msg' / 'Skeleton.msg').read_text()
    fields = tuple(' '.join(line.split()) for line in text.splitlines()
                   if line.strip() and not line.lstrip().startswith('#'))
    assert fields == bag.SKELETON_FIELDS
    assert bag.skeleton_msg_path() is not None
