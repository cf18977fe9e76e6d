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

"""The CMU ASF/AMC and BVH readers: agreement, the thorax trap, rest poses, lengths."""

import os
from pathlib import Path

from motionte_ros.body import skeleton
from motionte_ros.data import asf_amc
from motionte_ros.data import bvh
from motionte_ros.data import cmu_body
from motionte_ros.data import cmu_index
from motionte_ros.data.readers import detect_format, read_recording
import numpy as np
import pytest

FIXTURES = Path(__file__).resolve().parent / 'fixtures' / 'cmu'
ABOVE_THORAX = ('thorax', 'lowerneck', 'upperneck', 'head', 'lclavicle', 'lhumerus', 'lradius',
                'rclavicle', 'rhumerus', 'rradius')
WRIST_CHAIN = ('lwrist', 'lhand', 'lfingers', 'lthumb', 'rwrist', 'rhand', 'rfingers', 'rthumb')
BELOW_THORAX = tuple(n for n in cmu_body.OWN_POINT_NAMES
                     if n not in ABOVE_THORAX + WRIST_CHAIN)


def shared_cmu():
    """Return ../shared/data/cmu (or $MOTIONTE_DATA/cmu), skipping when absent."""
    root = Path(os.environ.get('MOTIONTE_DATA')
                or Path(__file__).resolve().parents[1].parent / 'shared' / 'data')
    if not (root / 'cmu' / 'INDEX.tsv').is_file():
        pytest.skip(f'shared CMU data not found under {root}')
    return root / 'cmu'


def amc_bvh_pairs(cmu: Path):
    """(amc, bvh, bvh frame offset) for every trial that exists in both formats."""
    pairs = []
    for amc in sorted((cmu / 'asfamc').glob('*/*.amc')):
        subject, trial = cmu_index.trial_ids(amc)
        bvh_path = cmu / 'bvh' / subject / f'{subject}_{trial}.bvh'
        if bvh_path.is_file():
            # 07_12_trim.amc is frames 2-246 of 07_12: one more frame to skip.
            pairs.append((amc, bvh_path, 1 if amc.stem.endswith('_trim') else 0))
    return pairs


def _read_pair(amc_path, bvh_path, extra_offset, asf_path=None):
    amc_rec = read_recording(amc_path, asf_path=asf_path, drop_incomplete_last_frame=True)
    motion = bvh.read_bvh_motion(bvh_path)
    start = 1 + extra_offset  # the T-pose, then the trim
    motion = bvh.BvhMotion(motion.skeleton, motion.values[start:start + amc_rec.num_frames],
                           motion.header_frame_time_s)
    return amc_rec, motion


def test_fixture_amc_and_bvh_agree_on_the_standard_body():
    amc_rec = read_recording(FIXTURES / 'asfamc' / '07' / '07_03.amc')
    bvh_rec = read_recording(FIXTURES / 'bvh' / '07' / '07_03.bvh')
    assert amc_rec.num_frames == bvh_rec.num_frames == 120  # T-pose dropped
    error_m = np.linalg.norm(amc_rec.positions_m - bvh_rec.positions_m, axis=-1).max()
    assert error_m < 1e-3
    assert amc_rec.name == bvh_rec.name == 'cmu/07_03'
    assert amc_rec.subject == '07' and amc_rec.action == 'walking'
    assert amc_rec.fps == bvh_rec.fps == 120.0  # from the index, not the header


def test_all_shared_amc_bvh_pairs_agree_within_1_mm():
    cmu = shared_cmu()
    pairs = amc_bvh_pairs(cmu)
    assert len(pairs) == 27
    for amc_path, bvh_path, extra in pairs:
        amc_rec, motion = _read_pair(amc_path, bvh_path, extra, None)  # each subject's own ASF
        bvh_positions = bvh.retargeted_positions(motion)
        error_m = np.linalg.norm(amc_rec.positions_m - bvh_positions, axis=-1).max()
        assert error_m < 1e-3, f'{amc_path.name}: {error_m * 1000:.3f} mm'


def _own_skeleton_errors_mm(amc_path, bvh_path, extra):
    skel = asf_amc.read_asf(amc_path.parent / f'{amc_path.parent.name}.asf')
    frames = asf_amc.read_amc(amc_path, skel, drop_incomplete_last_frame=True)
    motion = bvh.read_bvh_motion(bvh_path)
    num_frames = frames['root'].shape[0]
    motion = bvh.BvhMotion(motion.skeleton, motion.values[1 + extra:1 + extra + num_frames],
                           motion.header_frame_time_s)
    own_amc = asf_amc.own_skeleton_positions(skel, frames)
    own_bvh = bvh.own_skeleton_positions(motion)
    errors = np.linalg.norm(own_amc - own_bvh, axis=-1) * 1000  # (F, 31)
    return skel, {n: errors[:, k] for k, n in enumerate(cmu_body.OWN_POINT_NAMES)}


def _check_trap(skel, errors_mm):
    thorax_mm = skel.bones['thorax'].length * skel.unit_m * 1000
    # 116-125 mm for subjects 02, 05, 07, 35; subject 49's thorax is 107.8 mm.
    assert 100 < thorax_mm < 130
    for name in BELOW_THORAX:
        assert errors_mm[name].max() < 0.01, f'{name}: {errors_mm[name].max():.4f} mm'
    for name in ABOVE_THORAX:
        # A whole rigid translation by the thorax bone: constant over frames.
        assert np.allclose(errors_mm[name], thorax_mm, atol=0.05), name


def test_fixture_own_skeletons_differ_exactly_by_the_thorax():
    skel, errors_mm = _own_skeleton_errors_mm(FIXTURES / 'asfamc' / '07' / '07_03.amc',
                                              FIXTURES / 'bvh' / '07' / '07_03.bvh', 0)
    _check_trap(skel, errors_mm)
    assert skel.bones['thorax'].length * skel.unit_m == pytest.approx(0.12492, abs=1e-5)


def test_all_shared_own_skeletons_show_the_thorax_trap():
    cmu = shared_cmu()
    checked = set()
    for amc_path, bvh_path, extra in amc_bvh_pairs(cmu):
        if amc_path.parent.name == '03':
            continue  # no own ASF for subject 03
        _check_trap(*_own_skeleton_errors_mm(amc_path, bvh_path, extra))
        checked.add(amc_path.parent.name)
    assert checked == {'02', '05', '07', '35', '49'}


def _zero_amc(skel, path, num_frames=3):
    lines = [':FULLY-SPECIFIED', ':DEGREES']
    for frame in range(1, num_frames + 1):
        lines.append(str(frame))
        lines.append('root ' + ' '.join(['0'] * len(skel.root_order)))
        lines += [f'{n} ' + ' '.join(['0'] * len(b.dofs)) for n, b in skel.bones.items()
                  if b.dofs]
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_zero_angles_give_the_rest_pose(tmp_path):
    asf = FIXTURES / 'asfamc' / '07' / '07.asf'
    skel = asf_amc.read_asf(asf)
    amc = _zero_amc(skel, tmp_path / '07_99.amc')
    recording = asf_amc.read_asf_amc(amc, asf_path=asf, fps=120.0, description='walk')
    np.testing.assert_allclose(recording.positions_m,
                               np.broadcast_to(skeleton.rest_pose_m(), (3, 24, 3)), atol=1e-12)
    # The own skeleton at rest: each bone end is the sum of direction * length.
    own = asf_amc.own_skeleton_positions(skel, asf_amc.read_amc(amc, skel))
    femur_end = (skel.bones['lhipjoint'].direction * skel.bones['lhipjoint'].length
                 + skel.bones['lfemur'].direction * skel.bones['lfemur'].length) * skel.unit_m
    np.testing.assert_allclose(own[0, cmu_body.OWN_POINT_NAMES.index('lfemur')],
                               cmu_body.Q_CMU_TO_STANDARD @ femur_end, atol=1e-12)

    motion = bvh.read_bvh_motion(FIXTURES / 'bvh' / '07' / '07_03.bvh')
    zero = bvh.BvhMotion(motion.skeleton, np.zeros((2, motion.values.shape[1])), 1 / 120)
    np.testing.assert_allclose(bvh.retargeted_positions(zero),
                               np.broadcast_to(skeleton.rest_pose_m(), (2, 24, 3)), atol=1e-12)


def test_knee_flexion_moves_the_ankle_backwards(tmp_path):
    """Bend the knee: ltibia rx = 90 deg folds the shin straight back (hand-computed)."""
    asf = FIXTURES / 'asfamc' / '07' / '07.asf'
    skel = asf_amc.read_asf(asf)
    amc = _zero_amc(skel, tmp_path / '07_98.amc', num_frames=1)
    amc.write_text(amc.read_text().replace('ltibia 0', 'ltibia 90'))
    positions = asf_amc.read_asf_amc(amc, asf_path=asf, fps=120.0).positions_m[0]
    shin = positions[skeleton.JOINT_INDEX['left_ankle']] - positions[
        skeleton.JOINT_INDEX['left_knee']]
    length = skeleton.BONE_LENGTHS_M[skeleton.JOINT_INDEX['left_ankle']]
    np.testing.assert_allclose(shin, [-length, 0.0, 0.0], atol=1e-4)


def test_bone_lengths_are_the_standard_ones_in_every_frame():
    for path in (FIXTURES / 'asfamc' / '07' / '07_03.amc', FIXTURES / 'bvh' / '07' / '07_03.bvh',
                 FIXTURES / 'bvh' / '35' / '35_17.bvh'):
        lengths = skeleton.bone_lengths_of(read_recording(path).positions_m)
        np.testing.assert_allclose(lengths, np.broadcast_to(skeleton.BONE_LENGTHS_M,
                                                            lengths.shape), atol=1e-9)


def test_standard_frame_is_z_up_facing_x_with_left_at_plus_y():
    recording = read_recording(FIXTURES / 'asfamc' / '07' / '07_03.amc')
    p = recording.positions_m
    j = skeleton.JOINT_INDEX
    assert np.all(p[:, j['head'], 2] > p[:, j['pelvis'], 2] + 0.4)
    assert np.all(p[:, j['pelvis'], 2] > p[:, j['left_ankle'], 2] + 0.6)
    # Left is +Y in the body frame: the left hip is to the left of the pelvis
    # in the pelvis's own heading (the root rotation is kept, so project).
    across = p[:, j['left_hip']] - p[:, j['right_hip']]
    forward = p[-1, 0, :2] - p[0, 0, :2]  # the walk's direction
    left_of_forward = np.array([-forward[1], forward[0]])
    assert np.all(across[:, :2] @ left_of_forward > 0)


def test_bvh_reader_drops_the_t_pose_and_ignores_the_header_rate():
    path = FIXTURES / 'bvh' / '35' / '35_17.bvh'
    motion = bvh.read_bvh_motion(path)
    assert motion.values.shape == (61, 96)
    assert motion.header_frame_time_s == pytest.approx(1 / 120, rel=1e-3)
    recording = bvh.read_bvh(path, fps=30.0)
    assert recording.num_frames == 60 and recording.fps == 30.0
    assert recording.action == 'running' and recording.subject == '35'
    kept = bvh.read_bvh(path, drop_first_frame=False)
    assert kept.num_frames == 61


def test_bvh_rotation_order_comes_from_the_channels(tmp_path):
    text = ('HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition '
            'Zposition {order}\n JOINT A\n {{\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation '
            'Yrotation Xrotation\n  End Site\n  {{\n   OFFSET 0 1 0\n  }}\n }}\n}}\n'
            'MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 90 90 0 0 0 0\n')
    zx = tmp_path / 'zx.bvh'
    zx.write_text(text.replace('{order}', 'Zrotation Xrotation Yrotation')
                  .replace('{{', '{').replace('}}', '}'))
    xz = tmp_path / 'xz.bvh'
    xz.write_text(text.replace('{order}', 'Xrotation Zrotation Yrotation')
                  .replace('{{', '{').replace('}}', '}'))
    # Rz(90) @ Rx(90) @ (0, 1, 0) = (0, 0, 1); Rx(90) @ Rz(90) @ (0, 1, 0) = (-1, 0, 0).
    positions, _ = bvh.forward_kinematics(bvh.read_bvh_motion(zx))
    np.testing.assert_allclose(positions[0, 1], [1, 2, 4], atol=1e-12)
    positions, _ = bvh.forward_kinematics(bvh.read_bvh_motion(xz))
    np.testing.assert_allclose(positions[0, 1], [0, 2, 3], atol=1e-12)


def test_asf_parses_every_field():
    skel = asf_amc.read_asf(FIXTURES / 'asfamc' / '07' / '07.asf')
    assert set(skel.bones) == set(cmu_body.ASF_BONE_NAMES)
    assert skel.unit_m == pytest.approx(0.0564444, rel=1e-5)
    assert skel.root_order == ('tx', 'ty', 'tz', 'rx', 'ry', 'rz') and skel.root_axis == 'XYZ'
    femur = skel.bones['lfemur']
    assert femur.dofs == ('rx', 'ry', 'rz') and femur.axis_order == 'XYZ'
    np.testing.assert_allclose(femur.axis_deg, [0, 0, 20])
    assert femur.limits == ((-160.0, 20.0), (-70.0, 70.0), (-60.0, 70.0))
    assert femur.length == pytest.approx(6.92462)
    assert skel.parents['lfemur'] == 'lhipjoint' and skel.parents['lowerback'] == 'root'
    assert sum(len(b.dofs) for b in skel.bones.values()) + 6 == 62


def test_subject_without_asf_needs_one(tmp_path):
    amc = tmp_path / '03_01.amc'
    amc.write_text((FIXTURES / 'asfamc' / '07' / '07_03.amc').read_text())
    from motionte_ros.data.recording import MotionFileError
    with pytest.raises(MotionFileError, match='asf_path'):
        read_recording(amc)
    recording = read_recording(amc, asf_path=FIXTURES / 'asfamc' / '07' / '07.asf', fps=120.0)
    assert recording.subject == '03' and recording.name == 'cmu/03_01'


def test_readers_dispatch_by_extension_and_content(tmp_path):
    assert detect_format('x.amc') == 'amc' and detect_format('y.BVH') == 'bvh'
    deepmimic = tmp_path / 'clip.txt'
    deepmimic.write_text('{"Loop": "wrap", "Frames": []}')
    h36m = tmp_path / 'h36m.txt'
    h36m.write_text(','.join(['0.0'] * 99) + '\n')
    cmu = tmp_path / 'cmu.txt'
    cmu.write_text(','.join(['0.0'] * 117) + '\n')
    assert detect_format(deepmimic) == 'deepmimic'
    assert detect_format(h36m) == 'h36m'
    assert detect_format(cmu) == 'cmu_expmap'


DAZ_FIXTURE = FIXTURES / 'bvh_daz' / '60' / '60_01.bvh'


def test_a_daz_layout_bvh_is_placed_on_the_standard_body_by_joint_names():
    motion = bvh.read_bvh_motion(DAZ_FIXTURE)
    placed = bvh.placement(motion.skeleton)
    assert placed.layout == 'daz' and len(motion.skeleton.names) == 43
    assert {'leftEye', 'rightEye', 'lThumb1', 'rPinky2', 'lButtock'} <= set(placed.unplaced)
    assert not set(placed.unplaced) & {'hip', 'lThigh', 'rShin', 'lForeArm', 'rCollar'}
    recording = read_recording(DAZ_FIXTURE)
    assert recording.fps == 60.0 and recording.subject == '60' and recording.num_frames == 20
    assert recording.action == 'dancing' and 'leftEye' in recording.notes
    p = recording.positions_m
    np.testing.assert_allclose(skeleton.bone_lengths_of(p), np.broadcast_to(
        skeleton.BONE_LENGTHS_M, p.shape[:2]), atol=1e-9)
    # Each limb bone points where the DAZ bone points (own FK, y up -> Z up).
    own = bvh.forward_kinematics(motion)[0][1:] * bvh.DAZ_UNIT_M
    own = cmu_body.cmu_points_to_standard(own)
    names = motion.skeleton.names
    for std_from, std_to, daz_from, daz_to in (('left_knee', 'left_ankle', 'lShin', 'lFoot'),
                                               ('right_shoulder', 'right_elbow', 'rShldr',
                                                'rForeArm'),
                                               ('left_elbow', 'left_wrist', 'lForeArm',
                                                'lHand')):
        ours = p[:, skeleton.JOINT_INDEX[std_to]] - p[:, skeleton.JOINT_INDEX[std_from]]
        theirs = own[:, names.index(daz_to)] - own[:, names.index(daz_from)]
        cos = np.sum(ours * theirs, axis=1) / np.linalg.norm(ours, axis=1) / np.linalg.norm(
            theirs, axis=1)
        assert cos.min() > 0.9999, (std_from, std_to)
    # The standard hips' midpoint sits on the DAZ thighs' midpoint; the body is upright.
    hips = p[:, [skeleton.JOINT_INDEX['left_hip'], skeleton.JOINT_INDEX['right_hip']]]
    thighs = own[:, [names.index('lThigh'), names.index('rThigh')]]
    np.testing.assert_allclose(hips.mean(axis=1), thighs.mean(axis=1), atol=1e-9)
    assert (p[:, skeleton.JOINT_INDEX['head'], 2] - p[:, 0, 2]).min() > 0.4


def test_the_cmu_layout_names_the_joints_it_does_not_place():
    placed = bvh.placement(bvh.read_bvh_motion(FIXTURES / 'bvh' / '07' / '07_03.bvh').skeleton)
    assert placed.layout == 'cmu'
    assert set(placed.unplaced) == {'LeftToeBase', 'RightToeBase', 'Head', 'LeftFingerBase',
                                    'LeftHandIndex1', 'LThumb', 'RightFingerBase',
                                    'RightHandIndex1', 'RThumb'}


def test_a_bvh_whose_joints_cannot_be_placed_gets_one_line_naming_them(tmp_path):
    text = DAZ_FIXTURE.read_text().replace('JOINT lShin', 'JOINT lKnee')
    path = tmp_path / 'odd.bvh'
    path.write_text(text)
    with pytest.raises(bvh.MotionFileError) as e:
        read_recording(path, fps=60)
    message = str(e.value)
    assert '\n' not in message and "layout 'daz'" in message
    assert "lacks joints ['lShin']" in message and "cannot place: ['lKnee']" in message
