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

"""Malformed ASF, AMC and BVH files raise MotionFileError naming the file and line."""

from pathlib import Path
import re

from motionte_ros.data import asf_amc
from motionte_ros.data import bvh
from motionte_ros.data.readers import detect_format, read_recording
from motionte_ros.data.recording import MotionFileError
import pytest

FIXTURES = Path(__file__).resolve().parent / 'fixtures' / 'cmu'
ASF_TEXT = (FIXTURES / 'asfamc' / '07' / '07.asf').read_text()
AMC_LINES = (FIXTURES / 'asfamc' / '07' / '07_03.amc').read_text().splitlines()
BVH_LINES = (FIXTURES / 'bvh' / '07' / '07_03.bvh').read_text().splitlines()


def _line_of(lines, prefix, occurrence=0):
    hits = [i for i, line in enumerate(lines) if line.strip().startswith(prefix)]
    return hits[occurrence]


def _expect(exc_info, path, line=None, *words):
    message = str(exc_info.value)
    assert message.startswith(str(path)), message
    if line is not None:
        assert exc_info.value.line == line, message
        assert f'{path}:{line}:' in message
    for word in words:
        assert re.search(word, message), f'{word!r} not in {message!r}'


def _amc(tmp_path, lines):
    asf = tmp_path / '07.asf'
    asf.write_text(ASF_TEXT)
    path = tmp_path / '07_03.amc'
    path.write_text('\n'.join(lines) + '\n')
    return path, asf


def test_amc_truncated_inside_a_frame(tmp_path):
    cut = _line_of(AMC_LINES, 'lfoot', occurrence=2)
    path, asf = _amc(tmp_path, AMC_LINES[:cut])
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf_amc(path, asf_path=asf, fps=120.0)
    _expect(e, path, None, 'lacks bones', 'lfoot', 'truncated')
    frames = asf_amc.read_amc(path, asf_amc.read_asf(asf), drop_incomplete_last_frame=True)
    assert frames['root'].shape == (2, 6) and frames['ltibia'].shape == (2, 1)


def test_amc_wrong_dof_count(tmp_path):
    lines = list(AMC_LINES)
    k = _line_of(lines, 'ltibia', occurrence=1)
    lines[k] = 'ltibia 1.0 2.0'
    path, asf = _amc(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf_amc(path, asf_path=asf, fps=120.0)
    _expect(e, path, k + 1, 'ltibia: expected 1 values, got 2')


def test_amc_non_numeric_token(tmp_path):
    lines = list(AMC_LINES)
    k = _line_of(lines, 'rfemur', occurrence=3)
    lines[k] = 'rfemur 1.0 abc 3.0'
    path, asf = _amc(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf_amc(path, asf_path=asf, fps=120.0)
    _expect(e, path, k + 1, 'rfemur', 'expected numbers', 'abc')


def test_amc_unknown_bone(tmp_path):
    lines = list(AMC_LINES)
    k = _line_of(lines, 'head', occurrence=0)
    lines[k] = 'tail 1 2 3'
    path, asf = _amc(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf_amc(path, asf_path=asf, fps=120.0)
    _expect(e, path, k + 1, "unknown bone 'tail'")


def test_amc_without_frames(tmp_path):
    path, asf = _amc(tmp_path, [':FULLY-SPECIFIED', ':DEGREES'])
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf_amc(path, asf_path=asf, fps=120.0)
    _expect(e, path, None, 'no frames')


def test_asf_missing_section(tmp_path):
    path = tmp_path / 'bad.asf'
    path.write_text(ASF_TEXT.split(':hierarchy')[0])
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf(path)
    _expect(e, path, None, 'missing section :hierarchy')


def test_asf_unknown_bone_in_hierarchy(tmp_path):
    path = tmp_path / 'bad.asf'
    lines = ASF_TEXT.splitlines()
    k = _line_of(lines, 'lfemur ltibia')
    lines[k] = '    lfemur ltibia tail'
    path.write_text('\n'.join(lines))
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf(path)
    _expect(e, path, k + 1, "unknown bone 'tail'")


def test_asf_truncated_bone_and_bad_number(tmp_path):
    path = tmp_path / 'cut.asf'
    lines = ASF_TEXT.splitlines()
    path.write_text('\n'.join(lines[:_line_of(lines, 'length', occurrence=3) + 1]))
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf(path)
    _expect(e, path, None, "has no 'end'")
    k = _line_of(lines, 'length', occurrence=1)
    lines[k] = '     length 6.9x'
    path.write_text('\n'.join(lines))
    with pytest.raises(MotionFileError) as e:
        asf_amc.read_asf(path)
    _expect(e, path, k + 1, 'length: expected numbers')


def _bvh(tmp_path, lines, name='07_03.bvh'):
    path = tmp_path / name
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_bvh_truncated(tmp_path):
    path = _bvh(tmp_path, BVH_LINES[:-5])
    with pytest.raises(MotionFileError) as e:
        bvh.read_bvh(path, fps=120.0)
    _expect(e, path, None, 'header says 121 frames, file has 116', 'truncated')


def test_bvh_wrong_channel_count_and_non_numeric(tmp_path):
    lines = list(BVH_LINES)
    first = _line_of(lines, 'Frame Time') + 1
    lines[first + 4] = ' '.join(lines[first + 4].split()[:-1])
    path = _bvh(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        bvh.read_bvh(path, fps=120.0)
    _expect(e, path, first + 5, 'frame 5: expected 96 values, got 95')
    lines = list(BVH_LINES)
    lines[first + 7] = lines[first + 7].replace(lines[first + 7].split()[10], 'nan?', 1)
    path = _bvh(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        bvh.read_bvh(path, fps=120.0)
    _expect(e, path, first + 8, 'frame 8: expected numbers')


def test_bvh_missing_motion_and_unknown_joint(tmp_path):
    motion = _line_of(BVH_LINES, 'MOTION')
    path = _bvh(tmp_path, BVH_LINES[:motion])
    with pytest.raises(MotionFileError) as e:
        bvh.read_bvh(path, fps=120.0)
    _expect(e, path, None, 'missing MOTION')
    lines = [line.replace('LeftToeBase', 'LeftTail') for line in BVH_LINES]
    path = _bvh(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        bvh.read_bvh(path, fps=120.0)
    _expect(e, path, None, 'unknown joints', 'LeftTail')


def test_bvh_broken_hierarchy(tmp_path):
    lines = list(BVH_LINES)
    k = _line_of(lines, 'OFFSET', occurrence=2)
    lines[k] = '\t\tOFFSET 1.0 oops 2.0'
    path = _bvh(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        bvh.read_bvh(path, fps=120.0)
    _expect(e, path, k + 1, 'OFFSET: expected numbers')
    lines = list(BVH_LINES)
    k = _line_of(lines, 'CHANNELS', occurrence=3)
    lines[k] = lines[k].replace('Xrotation', 'Wrotation')
    path = _bvh(tmp_path, lines)
    with pytest.raises(MotionFileError) as e:
        bvh.read_bvh(path, fps=120.0)
    _expect(e, path, k + 1, 'unknown channels')


def test_bvh_rate_must_be_known(tmp_path):
    # Outside the CMU index a plausible header rate is used, and said to be.
    path = _bvh(tmp_path, BVH_LINES, name='clip.bvh')
    header = bvh.read_bvh(path)
    frame_time_s = bvh.read_bvh_motion(path).header_frame_time_s
    assert header.fps == pytest.approx(1 / frame_time_s)
    assert header.fps_source.startswith('the BVH header')
    for bad in ('0', '10', '0.0001'):   # no rate, 0.1 Hz, 10 kHz
        lines = [f'Frame Time: {bad}' if line.startswith('Frame Time') else line
                 for line in BVH_LINES]
        path = _bvh(tmp_path, lines, name='clip.bvh')
        with pytest.raises(MotionFileError) as e:
            bvh.read_bvh(path)
        _expect(e, path, None, 'pass fps=')
        given = bvh.read_bvh(path, fps=60.0)
        assert given.fps == 60.0 and given.fps_source == 'given'


def test_unknown_formats(tmp_path):
    path = tmp_path / 'x.c3d'
    path.write_text('')
    with pytest.raises(MotionFileError, match='unknown motion file type'):
        read_recording(path)
    path = tmp_path / 'x.txt'
    path.write_text('1,2,3\n')
    with pytest.raises(MotionFileError) as e:
        detect_format(path)
    _expect(e, path, 1, '3 comma-separated values; expected 99')
