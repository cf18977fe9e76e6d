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

"""
BVH files, and the CMU BVH conversions retargeted onto the standard body.

The skeleton is placed on the standard body by its joint names, in one of
two layouts (`placement`): the converter's `cmu` layout (root `Hips`, 31
joints, the ASF bones; shared cmu/bvh) and its DAZ-friendly `daz` layout
(root `hip`, abdomen, chest, collars, shldr/foreArm/hand, thigh/shin/foot,
plus eyes, fingers and buttocks; centimetres; shared cmu/bvh_daz).  The
joints a layout has no standard joint for (fingers, eyes, toes) are listed
in the recording's description; a skeleton that lacks a layout's joints
gets a one-line error naming them.

The channel order comes from the file (CMU: root Xposition Yposition
Zposition Zrotation Yrotation Xrotation, joints Zrotation Yrotation
Xrotation, i.e. R = Rz @ Ry @ Rx; DAZ joints Zrotation Xrotation Yrotation).
CMU conversion traps handled here: the
first frame is a T-pose added by the converter (dropped by default), the
header's Frame Time is always 1/120 s (the true rate comes from an argument
or the CMU index; the header only for a file the index does not know), and
the thorax and wrist joints have zero offsets (the retargeting onto the
standard body puts those bones back).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional, Tuple

from motionte_ros.body import kinematics
from motionte_ros.body import skeleton as standard
from motionte_ros.data import cmu_body
from motionte_ros.data import cmu_index
from motionte_ros.data import labels
from motionte_ros.data.recording import MissingOptionError, MotionFileError, Recording
import numpy as np

_POSITION_CHANNELS = ('Xposition', 'Yposition', 'Zposition')
_ROTATION_CHANNELS = ('Xrotation', 'Yrotation', 'Zrotation')


@dataclass(frozen=True)
class BvhSkeleton:
    """The HIERARCHY of a BVH file; offsets in file units."""

    source: str
    names: Tuple[str, ...]                 # joints, parents before children
    parents: Tuple[int, ...]               # -1 for the root
    offsets: np.ndarray                    # (J, 3)
    channels: Tuple[Tuple[str, ...], ...]  # per joint, in file order
    end_sites: Dict[int, np.ndarray]       # joint index -> (3,) end-site offset

    @property
    def num_channels(self) -> int:
        """Return the number of values per frame."""
        return sum(len(c) for c in self.channels)


@dataclass(frozen=True)
class BvhMotion:
    """A parsed BVH file: its skeleton and every frame as stored."""

    skeleton: BvhSkeleton
    values: np.ndarray          # (F, C) channel values, file units and degrees
    header_frame_time_s: float  # as written; not trusted for CMU files


def _tokens_with_lines(lines):
    for number, raw in enumerate(lines, start=1):
        for token in raw.split():
            yield number, token


def _parse_hierarchy(path, lines) -> Tuple[BvhSkeleton, int]:
    """Parse lines up to MOTION; return the skeleton and the index of the MOTION line."""
    motion_line = next((i for i, line in enumerate(lines) if line.strip() == 'MOTION'), None)
    if motion_line is None:
        raise MotionFileError(path, None, 'missing MOTION section')
    tokens = list(_tokens_with_lines(lines[:motion_line]))
    if not tokens or tokens[0][1] != 'HIERARCHY':
        raise MotionFileError(path, tokens[0][0] if tokens else 1, 'expected HIERARCHY')
    names, parents, offsets, channels, end_sites = [], [], [], [], {}
    stack = []          # indices of open joints; -2 marks an open End Site
    pending = None      # (name, line) of a ROOT/JOINT awaiting '{'
    pos = 1

    def take(count, what):
        nonlocal pos
        if pos + count > len(tokens):
            raise MotionFileError(path, tokens[-1][0], f'{what}: file ends early')
        chunk = tokens[pos:pos + count]
        pos += count
        return chunk

    def numbers(chunk, what):
        try:
            return [float(t) for _, t in chunk]
        except ValueError:
            raise MotionFileError(path, chunk[0][0], f'{what}: expected numbers, got '
                                                     f'{" ".join(t for _, t in chunk)!r}')

    while pos < len(tokens):
        line, token = tokens[pos]
        pos += 1
        if token in ('ROOT', 'JOINT'):
            if (token == 'ROOT') != (not names):
                raise MotionFileError(path, line, f'unexpected {token}')
            ((_, name),) = take(1, token)
            pending = (name, line)
        elif token == 'End':
            (_, site) = take(1, 'End Site')[0]
            if site != 'Site' or not stack or stack[-1] < 0:
                raise MotionFileError(path, line, "expected 'End Site' inside a joint")
            pending = ('', line)
        elif token == '{':
            if pending is None:
                raise MotionFileError(path, line, "unexpected '{'")
            if pending[0]:
                names.append(pending[0])
                parents.append(stack[-1] if stack else -1)
                offsets.append(None)
                channels.append(None)
                stack.append(len(names) - 1)
            else:
                stack.append(-2 - stack[-1])  # remember the owner joint, negative
            pending = None
        elif token == '}':
            if not stack:
                raise MotionFileError(path, line, "unbalanced '}'")
            stack.pop()
        elif token == 'OFFSET':
            if not stack:
                raise MotionFileError(path, line, 'OFFSET outside a joint')
            values = numbers(take(3, 'OFFSET'), 'OFFSET')
            if stack[-1] >= 0:
                offsets[stack[-1]] = values
            else:
                end_sites[-2 - stack[-1]] = np.array(values)
        elif token == 'CHANNELS':
            if not stack or stack[-1] < 0:
                raise MotionFileError(path, line, 'CHANNELS outside a joint')
            ((_, count_text),) = take(1, 'CHANNELS')
            if not count_text.isdigit():
                raise MotionFileError(path, line, f'CHANNELS: expected a count, got '
                                                  f'{count_text!r}')
            chunk = take(int(count_text), 'CHANNELS')
            names_ = tuple(t for _, t in chunk)
            bad = [c for c in names_ if c not in _POSITION_CHANNELS + _ROTATION_CHANNELS]
            if bad:
                raise MotionFileError(path, line, f'unknown channels {bad}')
            channels[stack[-1]] = names_
        else:
            raise MotionFileError(path, line, f'unexpected token {token!r} in HIERARCHY')
    if stack:
        raise MotionFileError(path, motion_line + 1, "expected '}' before MOTION")
    if not names:
        raise MotionFileError(path, motion_line + 1, 'HIERARCHY defines no joints')
    for name, offset, chans in zip(names, offsets, channels):
        if offset is None:
            raise MotionFileError(path, None, f'joint {name} has no OFFSET')
    skeleton = BvhSkeleton(str(path), tuple(names), tuple(parents), np.array(offsets),
                           tuple(c or () for c in channels), end_sites)
    return skeleton, motion_line


def read_bvh_motion(path) -> BvhMotion:
    """Parse any BVH file; raise MotionFileError naming the line on bad input."""
    path = Path(path)
    try:
        lines = path.read_text(errors='replace').splitlines()
    except OSError as e:
        raise MotionFileError(path, None, f'cannot read BVH file ({e})')
    skeleton, motion_line = _parse_hierarchy(path, lines)
    last = min(motion_line + 3, len(lines))
    header = [(i, lines[i].strip()) for i in range(motion_line + 1, last)]
    if len(header) < 2 or not header[0][1].startswith('Frames:') \
            or not header[1][1].startswith('Frame Time:'):
        raise MotionFileError(path, motion_line + 2, "expected 'Frames: N' and "
                                                     "'Frame Time: T' after MOTION")
    try:
        num_frames = int(header[0][1].split(':', 1)[1])
        frame_time_s = float(header[1][1].split(':', 1)[1])
    except ValueError:
        raise MotionFileError(path, motion_line + 2, 'expected a frame count and a frame time')
    first = motion_line + 3
    rows = [line for line in lines[first:] if line.strip()]
    num_channels = skeleton.num_channels
    if len(rows) < num_frames:
        raise MotionFileError(path, len(lines), f'header says {num_frames} frames, file has '
                                                f'{len(rows)} (truncated file?)')
    try:
        values = np.array(' '.join(rows[:num_frames]).split(), dtype=np.float64)
    except ValueError:
        values = None
    if values is None or values.size != num_frames * num_channels:
        _find_bad_row(path, lines, first, num_frames, num_channels)
    values = values.reshape(num_frames, num_channels)
    if not np.all(np.isfinite(values)):
        bad = int(np.argwhere(~np.isfinite(values))[0, 0])
        _find_bad_row(path, lines, first, bad + 1, num_channels, finite=True)
    return BvhMotion(skeleton, values, frame_time_s)


def _find_bad_row(path, lines, first, num_frames, num_channels, finite=False):
    frame = 0
    for i in range(first, len(lines)):
        parts = lines[i].split()
        if not parts:
            continue
        if len(parts) != num_channels:
            raise MotionFileError(path, i + 1, f'frame {frame + 1}: expected {num_channels} '
                                               f'values, got {len(parts)}')
        try:
            row = [float(p) for p in parts]
        except ValueError:
            raise MotionFileError(path, i + 1, f'frame {frame + 1}: expected numbers')
        if finite and not np.all(np.isfinite(row)):
            raise MotionFileError(path, i + 1, f'frame {frame + 1}: non-finite value')
        frame += 1
        if frame == num_frames:
            break
    raise MotionFileError(path, len(lines), f'expected {num_frames} frames of {num_channels} '
                                            f'values')


def local_rotations(motion: BvhMotion) -> Tuple[np.ndarray, np.ndarray]:
    """Root positions (F, 3) in file units and local rotations (F, J, 3, 3)."""
    skeleton = motion.skeleton
    num_frames = motion.values.shape[0]
    root_positions = np.zeros((num_frames, 3))
    rotations = np.tile(np.eye(3), (num_frames, len(skeleton.names), 1, 1))
    column = 0
    for j, chans in enumerate(skeleton.channels):
        block = motion.values[:, column:column + len(chans)]
        column += len(chans)
        rot_order = ''.join(c[0] for c in chans if c in _ROTATION_CHANNELS)
        rot_columns = [k for k, c in enumerate(chans) if c in _ROTATION_CHANNELS]
        if rot_order:
            # Intrinsic rotations in channel order: 'ZYX' means R = Rz @ Ry @ Rx.
            padded = np.zeros((num_frames, 3))
            padded[:, :len(rot_order)] = block[:, rot_columns]
            order = rot_order + ''.join(a for a in 'XYZ' if a not in rot_order)
            if len(set(rot_order)) == len(rot_order):
                rotations[:, j] = kinematics.euler_to_matrix(padded, order)
            else:
                for k, axis in enumerate(rot_order):
                    angles = np.zeros((num_frames, 3))
                    angles[:, 0] = block[:, rot_columns[k]]
                    rest = ''.join(a for a in 'XYZ' if a != axis)
                    rotations[:, j] = rotations[:, j] @ kinematics.euler_to_matrix(
                        angles, axis + rest)
        if skeleton.parents[j] < 0:
            for k, c in enumerate(chans):
                if c in _POSITION_CHANNELS:
                    root_positions[:, _POSITION_CHANNELS.index(c)] = block[:, k]
    return root_positions, rotations


def forward_kinematics(motion: BvhMotion) -> Tuple[np.ndarray, np.ndarray]:
    """Joint positions (F, J, 3) in file units and global rotations (F, J, 3, 3)."""
    root_positions, rotations = local_rotations(motion)
    skeleton = motion.skeleton
    return kinematics.forward_kinematics(skeleton.parents, skeleton.offsets, rotations,
                                         root_positions)


# The DAZ layout: standard joint -> (the BVH joint whose rotation turns the
# standard bone that ends there, the BVH joint the bone points to in the rest
# pose, or '' to keep the standard bone's own rest direction).  Trunk bones keep
# the standard body's shape, turned by the hip, abdomen, chest and neck; limb
# bones point where the DAZ bones point.  A collar sits mid-clavicle, so collar
# and shoulder both follow the clavicle (collar -> shldr), as for CMU.
DAZ_PLACEMENT: Dict[str, Tuple[str, str]] = {
    'spine1': ('hip', ''), 'spine2': ('abdomen', ''), 'spine3': ('chest', ''),
    'neck': ('chest', ''), 'head': ('neck', ''),
}
for _std_side, _daz_side in (('left', 'l'), ('right', 'r')):
    DAZ_PLACEMENT.update({
        f'{_std_side}_hip': ('hip', ''),
        f'{_std_side}_knee': (f'{_daz_side}Thigh', f'{_daz_side}Shin'),
        f'{_std_side}_ankle': (f'{_daz_side}Shin', f'{_daz_side}Foot'),
        f'{_std_side}_foot': (f'{_daz_side}Foot', '<end>'),
        f'{_std_side}_collar': (f'{_daz_side}Collar', f'{_daz_side}Shldr'),
        f'{_std_side}_shoulder': (f'{_daz_side}Collar', f'{_daz_side}Shldr'),
        f'{_std_side}_elbow': (f'{_daz_side}Shldr', f'{_daz_side}ForeArm'),
        f'{_std_side}_wrist': (f'{_daz_side}ForeArm', f'{_daz_side}Hand'),
        f'{_std_side}_hand': (f'{_daz_side}Hand', f'{_daz_side}Mid1'),
    })
assert set(DAZ_PLACEMENT) == set(standard.JOINT_NAMES[1:])
# The DAZ root sits between the thighs, the standard pelvis above its hips: the
# pelvis goes where the standard hips' midpoint lands on the thighs' midpoint.
DAZ_HIP_JOINTS = ('lThigh', 'rThigh')
DAZ_UNIT_M = 0.01   # DAZ-layout BVH lengths are centimetres

# Layout -> the joint names it needs.
LAYOUT_JOINTS: Dict[str, Tuple[str, ...]] = {
    'cmu': tuple(cmu_body.BVH_JOINT_TO_ASF_BONE),
    'daz': tuple(dict.fromkeys(
        ['hip'] + [n for pair in DAZ_PLACEMENT.values() for n in pair
                   if n and n != '<end>'])),
}
# Joints a layout knows but places nothing from (they may be absent).
LAYOUT_EXTRA_JOINTS: Dict[str, Tuple[str, ...]] = {
    'cmu': (),
    'daz': ('head', 'leftEye', 'rightEye', 'lButtock', 'rButtock') + tuple(
        f'{side}{finger}{k}' for side in 'lr'
        for finger in ('Thumb', 'Index', 'Mid', 'Ring', 'Pinky') for k in (1, 2)
        if (finger, k) != ('Mid', 1)),
}
# Joints of the cmu layout whose ASF bones no standard joint uses.
_CMU_USED = {'Hips'} | {n for n, bone in cmu_body.BVH_JOINT_TO_ASF_BONE.items()
                        if bone in cmu_body.STANDARD_JOINT_TO_ASF_BONE.values()}


@dataclass(frozen=True)
class Placement:
    """How a BVH skeleton is placed on the standard body, found from its joint names."""

    layout: str                   # a key of LAYOUT_JOINTS
    unplaced: Tuple[str, ...]     # the file's joints no standard joint is placed from


def placement(skeleton: BvhSkeleton) -> Placement:
    """Find the layout of a skeleton by its joint names; raise MotionFileError naming gaps."""
    names = set(skeleton.names)
    missing = {layout: [n for n in needed if n not in names]
               for layout, needed in LAYOUT_JOINTS.items()}
    layout = min(missing, key=lambda k: (len(missing[k]) / len(LAYOUT_JOINTS[k]), k))
    if missing[layout]:
        unknown = sorted(names - set(LAYOUT_JOINTS[layout] + LAYOUT_EXTRA_JOINTS[layout]))
        raise MotionFileError(skeleton.source, None, (
            f'cannot place the skeleton on the standard body: closest layout {layout!r} '
            f'(root {LAYOUT_JOINTS[layout][0]!r}) lacks joints {missing[layout]}'
            + (f'; unknown joints it cannot place: {unknown}' if unknown else '')))
    if layout == 'cmu':
        extra = [n for n in skeleton.names if n not in cmu_body.BVH_JOINT_TO_ASF_BONE]
        if extra:
            raise MotionFileError(skeleton.source, None, f'not a CMU BVH: unknown joints '
                                                         f'{extra}')
        unplaced = tuple(n for n in skeleton.names if n not in _CMU_USED)
    else:
        used = set(LAYOUT_JOINTS['daz'])
        unplaced = tuple(n for n in skeleton.names if n not in used)
    return Placement(layout, unplaced)


def _check_cmu(skeleton: BvhSkeleton):
    if placement(skeleton).layout != 'cmu':
        raise MotionFileError(skeleton.source, None, 'not a CMU BVH: root joint '
                                                     f'{skeleton.names[0]!r}, expected Hips')


def _daz_retargeted(motion: BvhMotion, unit_m: float) -> np.ndarray:
    """Place the standard body on a DAZ-layout BVH, (F, 24, 3) metres, standard frame."""
    skeleton = motion.skeleton
    index = {n: j for j, n in enumerate(skeleton.names)}
    root_positions, local = local_rotations(motion)
    global_rotations = kinematics.local_to_global(skeleton.parents, local)   # (F, J, 3, 3)
    rest = np.zeros((len(skeleton.names), 3))                               # rest positions
    for j, parent in enumerate(skeleton.parents):
        rest[j] = (rest[parent] if parent >= 0 else 0.0) + skeleton.offsets[j]
    q = cmu_body.Q_CMU_TO_STANDARD   # DAZ axes are the CMU ones: x left, y up, z forward
    num_frames = motion.values.shape[0]
    segments = np.tile(np.eye(3), (num_frames, standard.NUM_JOINTS, 1, 1))
    directions = np.array(standard.REST_OFFSETS_M)
    for j, name in enumerate(standard.JOINT_NAMES[1:], start=1):
        driver, target = DAZ_PLACEMENT[name]
        segments[:, j] = kinematics.conjugate_rotations(q, global_rotations[:, index[driver]])
        if target == '<end>':
            end = skeleton.end_sites.get(index[driver])
            if end is None:
                raise MotionFileError(skeleton.source, None, f'joint {driver} needs an End '
                                                             f'Site (the toes)')
            directions[j] = q @ end
        elif target:
            directions[j] = q @ (rest[index[target]] - rest[index[driver]])
    positions_m = kinematics.forward_kinematics(skeleton.parents, skeleton.offsets * unit_m,
                                                local, root_positions * unit_m)[0]
    hips_m = kinematics.change_frame(q, positions_m[:, [index[n] for n in DAZ_HIP_JOINTS]]
                                     .mean(axis=1))                               # (F, 3)
    standard_hips = standard.REST_OFFSETS_M[[standard.JOINT_INDEX['left_hip'],
                                             standard.JOINT_INDEX['right_hip']]].mean(axis=0)
    pelvis_m = hips_m - segments[:, standard.JOINT_INDEX['left_hip']] @ standard_hips
    return kinematics.retarget_to_standard(segments, pelvis_m, directions)


def own_skeleton_positions(motion: BvhMotion, unit_m: float = cmu_body.CMU_UNIT_M
                           ) -> np.ndarray:
    """
    Plain FK on a CMU BVH's own skeleton, (F, 31, 3) metres, standard frame.

    Point k is the end of ASF bone cmu_body.OWN_POINT_NAMES[k], i.e. the
    position of a child of the BVH joint carrying that bone (or its end site);
    point 0 is the root.  Zero-offset joints make thorax and wrist vanish.
    """
    skeleton = motion.skeleton
    _check_cmu(skeleton)
    positions, rotations = forward_kinematics(motion)
    ends = {'root': positions[:, 0]}
    for j, name in enumerate(skeleton.names[1:], start=1):
        bone = cmu_body.BVH_JOINT_TO_ASF_BONE[name]
        children = [k for k, p in enumerate(skeleton.parents) if p == j]
        if children:
            ends[bone] = positions[:, children[0]]
        elif j in skeleton.end_sites:
            ends[bone] = positions[:, j] + rotations[:, j] @ skeleton.end_sites[j]
        else:
            ends[bone] = positions[:, j]
    points = np.stack([ends[n] for n in cmu_body.OWN_POINT_NAMES], axis=1)  # (F, 31, 3)
    return cmu_body.cmu_points_to_standard(points * unit_m)


def retargeted_positions(motion: BvhMotion, unit_m: Optional[float] = None) -> np.ndarray:
    """
    Retarget BVH frames of either layout onto the standard body, (F, 24, 3) metres.

    `unit_m`: metres per file unit; None takes the layout's (CMU ASF units, DAZ cm).
    """
    skeleton = motion.skeleton
    if placement(skeleton).layout == 'daz':
        return _daz_retargeted(motion, DAZ_UNIT_M if unit_m is None else unit_m)
    unit_m = cmu_body.CMU_UNIT_M if unit_m is None else unit_m
    root_positions, local = local_rotations(motion)
    global_rotations = kinematics.local_to_global(skeleton.parents, local)
    bones = {cmu_body.BVH_JOINT_TO_ASF_BONE[n]: global_rotations[:, j]
             for j, n in enumerate(skeleton.names)}
    return cmu_body.retarget_cmu(bones, (root_positions + skeleton.offsets[0]) * unit_m)


# Header rates believed for files outside the CMU index, Hz: motion capture
# runs at 24-480 Hz; a Frame Time of 0 or 10 s is a broken header.
PLAUSIBLE_HEADER_FPS = (5.0, 1000.0)


def read_bvh(path, fps: Optional[float] = None, description: Optional[str] = None,
             drop_first_frame: bool = True, unit_m: Optional[float] = None) -> Recording:
    """
    Read a CMU BVH conversion (cmu or daz layout) retargeted onto the standard body.

    `fps` defaults to the CMU index; for a file the index does not know, to
    the header's Frame Time when its rate is within PLAUSIBLE_HEADER_FPS
    (CMU conversions claim 120 Hz whatever the trial's rate); with neither,
    a MissingOptionError asks for it.  The recording's `fps_source` says
    which was used.  The converter's T-pose first frame is dropped unless
    `drop_first_frame` is False.
    """
    path = Path(path)
    motion = read_bvh_motion(path)
    placed = placement(motion.skeleton)
    index_fps, index_description = cmu_index.trial_info(path)
    if fps is not None:
        fps_source = 'given'
    elif index_fps is not None:
        fps, fps_source = index_fps, 'the CMU index'
    else:
        frame_time_s = motion.header_frame_time_s
        header_fps = 1.0 / frame_time_s if frame_time_s > 0 else 0.0
        low, high = PLAUSIBLE_HEADER_FPS
        if not low <= header_fps <= high:
            raise MissingOptionError(
                path, 'fps', f'frame rate unknown: the CMU index has no entry and the '
                             f"header's Frame Time {frame_time_s:g} s is not a rate between "
                             f'{low:g} and {high:g} Hz')
        fps, fps_source = header_fps, f'the BVH header (Frame Time {frame_time_s:g} s)'
    if drop_first_frame:
        if motion.values.shape[0] < 2:
            raise MotionFileError(path, None, 'expected a T-pose frame and at least one more')
        motion = BvhMotion(motion.skeleton, motion.values[1:], motion.header_frame_time_s)
    description = index_description if description is None else description
    try:
        subject, trial = cmu_index.trial_ids(path)
        name = f'cmu/{subject}_{trial}'
    except ValueError:
        subject, name = path.stem.split('_')[0], f'cmu/{path.stem}'
    return Recording(name=name, positions_m=retargeted_positions(motion, unit_m),
                     fps=float(fps), subject=subject,
                     action=labels.action_from_cmu_description(description),
                     source=str(path), description=description, fps_source=fps_source,
                     notes=(f'BVH {placed.layout} layout; joints not placed: '
                            f'{", ".join(placed.unplaced) or "none"}'))
