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

"""The demo on recordings outside the CMU index: --fps, --asf, and what it says it used."""

import json
from pathlib import Path

from motionte_ros.data import cmu_index
from motionte_ros.data.readers import read_user_recording, RecordingOptions
from motionte_ros.data.recording import MotionFileError
from motionte_ros.tools import demo
import pytest

FIXTURES = Path(__file__).resolve().parent / 'fixtures' / 'cmu'
REPEATS = 4   # the fixtures are 0.5-1 s; a forecast of 100 frames at 60 Hz needs 1.8 s


def long_bvh(folder: Path, name: str = '16_15.bvh', frame_time: str = None) -> Path:
    """Write the 35_17 fixture with its frames repeated, under a name the index lacks."""
    lines = (FIXTURES / 'bvh' / '35' / '35_17.bvh').read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith('Frame Time')) + 1
    tpose, frames = lines[start], lines[start + 1:]
    header = [f'Frames: {1 + REPEATS * len(frames)}' if line.startswith('Frames:') else line
              for line in lines[:start]]
    if frame_time is not None:
        header[-1] = f'Frame Time: {frame_time}'
    path = folder / name
    path.write_text('\n'.join(header + [tpose] + frames * REPEATS) + '\n')
    return path


def long_amc(folder: Path, name: str = '16_15.amc', shift_frames: int = 0) -> Path:
    """Write the 07_03 AMC fixture with its frames repeated (from `shift_frames` on)."""
    lines = (FIXTURES / 'asfamc' / '07' / '07_03.amc').read_text().splitlines()
    first = next(i for i, line in enumerate(lines) if line.strip().isdigit())
    header, body = lines[:first], lines[first:]
    frames, block = [], []
    for line in body:
        if line.strip().isdigit():
            if block:
                frames.append(block)
            block = []
        else:
            block.append(line)
    frames.append(block)
    shift = shift_frames % len(frames)
    frames = frames[shift:] + frames[:shift]
    out = list(header)
    for k, block in enumerate(frames * REPEATS, start=1):
        out += [str(k)] + block
    path = folder / name
    path.write_text('\n'.join(out) + '\n')
    return path


@pytest.fixture
def outside(tmp_path):
    """Return a folder with no CMU index above it, and an ASF under another name."""
    folder = tmp_path / 'recordings'
    folder.mkdir()
    assert cmu_index.find_index_root(folder / 'x.bvh') is None
    (tmp_path / 'skeletons').mkdir()
    asf = tmp_path / 'skeletons' / 'subject07.asf'
    asf.write_bytes((FIXTURES / 'asfamc' / '07' / '07.asf').read_bytes())
    return folder, asf


def test_a_bvh_outside_the_index_takes_its_header_rate_and_says_so(outside):
    folder, _ = outside
    recording = read_user_recording(long_bvh(folder))
    assert recording.fps == pytest.approx(120.0, rel=1e-4)
    assert recording.fps_source.startswith('the BVH header')
    given = read_user_recording(long_bvh(folder), RecordingOptions(fps=60.0))
    assert given.fps == 60.0 and given.fps_source == '--fps 60'
    assert recording.num_frames == REPEATS * 60   # the T-pose dropped


def test_a_camera_trackers_recording_is_forecast_by_the_tracker_model(outside, capsys):
    kinect = next((FIXTURES.parent / 'kinect_v2' / 'laban').glob('*.csv'))
    assert demo.check_source(str(kinect), RecordingOptions()) == ('', True)
    folder, _ = outside
    assert demo.check_source(str(long_bvh(folder)), RecordingOptions()) == ('', False)
    assert demo.check_source(None, RecordingOptions()) == ('', False)   # the shipped clip
    assert 'from the RelativeTime column' in capsys.readouterr().out


def test_errors_name_the_option_the_caller_offers(outside, capsys):
    folder, asf = outside
    broken = long_bvh(folder, 'broken.bvh', frame_time='0')
    with pytest.raises(MotionFileError, match=r'pass --fps$'):
        read_user_recording(broken)
    with pytest.raises(MotionFileError, match=r'pass parameter fps$'):
        read_user_recording(broken, option_names={'fps': 'parameter fps'})
    amc = long_amc(folder)
    with pytest.raises(MotionFileError, match=r'no ASF skeleton .*; pass --asf$'):
        read_user_recording(amc)
    # The demo stops before any node starts, with one line and exit status 2.
    assert demo.main([str(amc)]) == 2
    assert demo.main([str(broken)]) == 2
    assert demo.main([str(amc), '--asf', str(folder / 'nowhere.asf')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and err[0].startswith('demo: ') and err[0].endswith('pass --asf')
    assert err[1].endswith('pass --fps') and '--asf' in err[2] and 'not found' in err[2]
    with pytest.raises(SystemExit) as e:
        demo.main([str(amc), '--fps', '0'])
    assert e.value.code == 2 and '--fps' in capsys.readouterr().err


def _played(out_dir: Path) -> dict:
    report = json.loads((out_dir / 'report.json').read_text())
    assert report['counts']['skeletons'] > 0 and report['counts']['forecasts'] > 0, report
    return report


def test_the_demo_replays_bvh_and_amc_files_outside_the_index(outside, tmp_path,
                                                              shipped_shape_checkpoint, capsys):
    pytest.importorskip('rclpy')
    folder, asf = outside
    bvh = long_bvh(folder)
    out = tmp_path / 'demo_bvh'
    code = demo.main([str(bvh), '--duration-s', '4', '--model', str(shipped_shape_checkpoint),
                      '--out-dir', str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed + (out / 'logs' / 'replay_node.log').read_text()
    assert 'frame rate 120 Hz from the BVH header' in printed
    replay_log = (out / 'logs' / 'replay_node.log').read_text()
    assert '16_15.bvh: frame rate 120 Hz from the BVH header' in replay_log
    _played(out)

    amc = long_amc(folder)
    out = tmp_path / 'demo_amc'
    code = demo.main([str(amc), '--asf', str(asf), '--fps', '60', '--duration-s', '5',
                      '--model', str(shipped_shape_checkpoint), '--out-dir', str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed + (out / 'logs' / 'replay_node.log').read_text()
    assert f'{amc}: {REPEATS * 120} frames, frame rate 60 Hz from --fps 60' in printed
    replay_log = (out / 'logs' / 'replay_node.log').read_text()
    assert '16_15.amc: frame rate 60 Hz from parameter fps 60' in replay_log
    # Played at the rate given: 480 frames last 8 s at 60 Hz (4 s at the AMC default).
    assert f"body '0': {REPEATS * 120} frames, 8.00 s" in replay_log
    _played(out)


def test_the_replay_node_names_its_parameters(outside, tmp_path):
    pytest.importorskip('rclpy')
    from ros_helpers import node_process
    folder, asf = outside
    amc = long_amc(folder)
    log = tmp_path / 'replay.log'
    args = ['-m', 'motionte_ros.ros.replay_node', '--ros-args', '-p', f'files:=[{amc}]']
    with node_process(args, log) as proc:
        assert proc.wait(timeout=60) == 1
    assert 'pass parameter asf_path' in log.read_text()
    with node_process(args + ['-p', f'asf_path:={asf}', '-p', 'fps:=-1.0'], log) as proc:
        assert proc.wait(timeout=60) == 1
    assert 'fps must be >= 0' in log.read_text()


def test_the_demo_table_and_figure_show_global_error_beside_the_pose_error(tmp_path):
    import numpy as np
    from motionte_ros.body import skeleton
    pose = np.array(skeleton.rest_pose_m())
    m = {'horizons_ms': [80.0, 1000.0], 'mean_error_mm': [10.0, 50.0],
         'baseline_error_mm': [12.0, 60.0], 'global_error_mm': [15.0, 120.0],
         'global_baseline_mm': [30.0, 800.0], 'counts': [3, 1],
         'frame_error_mm': [10.0] * 60, 'frame_baseline_mm': [12.0] * 60,
         'frame_period_ns': 16_666_667, 'forecasts': 4, 'completed': 1, 'dropped': 0,
         'resets': 0}
    report = {'bodies': {'b': {'h_te': m}}, 'counts': {'skeletons': 1, 'forecasts': 4,
                                                       'actions': 0},
              'last_matched': {'b': {'forecast_m': np.repeat(pose[None], 60, 0).tolist(),
                                     'truth_m': np.repeat(pose[None], 60, 0).tolist(),
                                     'frame_period_ns': 16_666_667}}}
    table = demo.summary_table(report)
    rows = {line.split()[0] + ' ' + line.split()[1]: line.split()[2:]
            for line in table.splitlines() if 'mm ' in line}
    assert rows['h_te global_mm'] == ['15.0', '120.0']
    assert rows['zero_velocity global_mm'] == ['30.0', '800.0']
    assert rows['h_te pose_mm'] == ['10.0', '50.0']
    assert demo.plot_report(report, tmp_path / 'd.png').read_bytes()[:4] == b'\x89PNG'
