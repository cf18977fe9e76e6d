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
Acclaim ASF skeletons and AMC motions (the CMU originals).

ASF transform (column vectors): for each bone, C is the rotation given by
its `axis` (Euler angles in the stated order), M the rotation given by the
AMC dof values (in the dof order); the local rotation is L = C @ M @ C^-1,
the global one parent_global @ L, and the bone's end is its start plus
global @ (direction * length).  Directions and axes are in the global rest
frame, which is the CMU frame (x left, y up, z forward).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional, Tuple

from motionte_ros.body import kinematics
from motionte_ros.data import cmu_body
from motionte_ros.data import cmu_index
from motionte_ros.data import labels
from motionte_ros.data.recording import MissingOptionError, MotionFileError, Recording
import numpy as np

_ROTATION_DOFS = ('rx', 'ry', 'rz')
_KNOWN_DOFS = ('rx', 'ry', 'rz', 'tx', 'ty', 'tz', 'l')


@dataclass(frozen=True)
class AsfBone:
    """One ASF bone, lengths in ASF units and angles in degrees."""

    name: str
    direction: np.ndarray        # (3,) unit vector, global rest frame
    length: float                # ASF length units
    axis_deg: np.ndarray         # (3,) Euler angles of the bone's axis frame, degrees
    axis_order: str              # e.g. 'XYZ': the order the axis angles are applied
    dofs: Tuple[str, ...]        # e.g. ('rx', 'ry', 'rz'), in AMC value order
    limits: Tuple[Tuple[float, float], ...]  # one (min, max) per dof


@dataclass(frozen=True)
class AsfSkeleton:
    """A parsed ASF file."""

    source: str
    name: str
    unit_m: float                      # metres per ASF length unit
    root_order: Tuple[str, ...]        # e.g. ('tx', 'ty', 'tz', 'rx', 'ry', 'rz')
    root_axis: str                     # e.g. 'XYZ'
    root_position: np.ndarray          # (3,) ASF units
    root_orientation_deg: np.ndarray   # (3,) degrees
    bones: Dict[str, AsfBone]          # in file order
    parents: Dict[str, str]            # bone -> parent bone or 'root'

    def order(self) -> Tuple[str, ...]:
        """Return the bone names with parents before children."""
        ordered, pending = [], list(self.bones)
        placed = {'root'}
        while pending:
            ready = [b for b in pending if self.parents[b] in placed]
            if not ready:
                raise MotionFileError(self.source, None, f'a cycle in :hierarchy among {pending}')
            for b in ready:
                ordered.append(b)
                placed.add(b)
                pending.remove(b)
        return tuple(ordered)


def _floats(tokens, path, line, what):
    try:
        return [float(t) for t in tokens]
    except ValueError:
        raise MotionFileError(path, line, f'{what}: expected numbers, got {" ".join(tokens)!r}')


def _rotation_from_axis(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Rotation of Euler angles applied in `order` about fixed axes: R = R_last ... R_first."""
    angles_deg = np.asarray(angles_deg, dtype=np.float64)
    return kinematics.euler_to_matrix(angles_deg[..., ::-1], order[::-1].upper())


def read_asf(path) -> AsfSkeleton:
    """Parse an ASF skeleton file; raise MotionFileError naming the line on bad input."""
    path = Path(path)
    try:
        lines = path.read_text(errors='replace').splitlines()
    except OSError as e:
        raise MotionFileError(path, None, f'cannot read ASF file ({e})')
    sections: Dict[str, list] = {}
    current = None
    for number, raw in enumerate(lines, start=1):
        text = raw.split('#', 1)[0].strip()
        if not text:
            continue
        if text.startswith(':'):
            keyword, _, rest = text[1:].partition(' ')
            current = keyword.lower()
            sections[current] = []
            if rest.strip():
                sections[current].append((number, rest.split()))
            continue
        if current is None:
            raise MotionFileError(path, number, f'expected a :keyword line, got {text!r}')
        sections[current].append((number, text.split()))
    for needed in ('root', 'bonedata'):
        if needed not in sections:
            raise MotionFileError(path, None, f'missing section :{needed}')

    unit_m, angle_scale = cmu_body.CMU_UNIT_M, 1.0
    for number, tokens in sections.get('units', []):
        if tokens[0] == 'length':
            (length,) = _floats(tokens[1:2], path, number, 'units length')
            if not length > 0:
                raise MotionFileError(path, number, f'expected a positive length unit, '
                                                    f'got {length}')
            unit_m = cmu_body.INCH_M / length
        elif tokens[0] == 'angle':
            if tokens[1:2] not in (['deg'], ['rad']):
                raise MotionFileError(path, number, f'expected angle deg or rad, got {tokens}')
            angle_scale = 1.0 if tokens[1] == 'deg' else 180.0 / np.pi

    root = {t[0].lower(): (n, t[1:]) for n, t in sections['root']}
    for key in ('order', 'axis'):
        if key not in root:
            raise MotionFileError(path, sections['root'][0][0] if sections['root'] else None,
                                  f':root needs an {key!r} line')
    root_order = tuple(t.lower() for t in root['order'][1])
    bad = [d for d in root_order if d not in _KNOWN_DOFS]
    if bad or len(root_order) == 0:
        raise MotionFileError(path, root['order'][0], f'unknown root dofs {bad or root_order}')
    root_axis = root['axis'][1][0].upper() if root['axis'][1] else ''
    if sorted(root_axis) != ['X', 'Y', 'Z']:
        raise MotionFileError(path, root['axis'][0], f'expected a root axis order like XYZ, '
                                                     f'got {root_axis!r}')
    position = np.zeros(3)
    orientation = np.zeros(3)
    if 'position' in root:
        position = np.array(_floats(root['position'][1][:3], path, root['position'][0],
                                    'root position'))
    if 'orientation' in root:
        orientation = np.array(_floats(root['orientation'][1][:3], path,
                                       root['orientation'][0], 'root orientation')) * angle_scale

    bones = _parse_bonedata(path, sections['bonedata'], angle_scale)
    if 'hierarchy' not in sections:
        raise MotionFileError(path, None, 'missing section :hierarchy')
    parents = _parse_hierarchy(path, sections['hierarchy'], bones)
    skeleton = AsfSkeleton(str(path), (sections.get('name') or [(0, [''])])[0][1][0], unit_m,
                           root_order, root_axis, position, orientation, bones, parents)
    skeleton.order()
    return skeleton


def _parse_bonedata(path, entries, angle_scale) -> Dict[str, AsfBone]:
    bones: Dict[str, AsfBone] = {}
    block = None
    for number, tokens in entries:
        key = tokens[0].lower()
        if key == 'begin':
            if block is not None:
                raise MotionFileError(path, number, "expected 'end' before the next 'begin'")
            block = {'line': number, 'limits': []}
        elif block is None:
            raise MotionFileError(path, number, f"expected 'begin' in :bonedata, got {key!r}")
        elif key == 'end':
            for field in ('name', 'direction', 'length', 'axis'):
                if field not in block:
                    raise MotionFileError(path, number, f'bone starting at line '
                                                        f'{block["line"]} has no {field!r}')
            dofs = block.get('dof', ())
            if block['limits'] and len(block['limits']) != len(dofs):
                raise MotionFileError(path, number, f'bone {block["name"]}: '
                                                    f'{len(block["limits"])} limits for '
                                                    f'{len(dofs)} dofs')
            bones[block['name']] = AsfBone(
                block['name'], block['direction'], block['length'], block['axis'],
                block['axis_order'], dofs, tuple(block['limits']))
            block = None
        elif key == 'name':
            if len(tokens) != 2:
                raise MotionFileError(path, number, 'expected: name <bone>')
            if tokens[1] in bones or tokens[1] == 'root':
                raise MotionFileError(path, number, f'bone {tokens[1]!r} defined twice')
            block['name'] = tokens[1]
        elif key == 'id':
            pass
        elif key == 'direction':
            values = _floats(tokens[1:], path, number, 'direction')
            if len(values) != 3:
                raise MotionFileError(path, number, f'direction: expected 3 numbers, '
                                                    f'got {len(values)}')
            direction = np.array(values)
            norm = np.linalg.norm(direction)
            block['direction'] = direction / norm if norm > 0 else direction
        elif key == 'length':
            values = _floats(tokens[1:], path, number, 'length')
            if len(values) != 1 or values[0] < 0:
                raise MotionFileError(path, number, 'length: expected one number >= 0')
            block['length'] = values[0]
        elif key == 'axis':
            if len(tokens) != 5 or sorted(tokens[4].upper()) != ['X', 'Y', 'Z']:
                raise MotionFileError(path, number, 'axis: expected 3 angles and an order '
                                                    'like XYZ')
            block['axis'] = np.array(_floats(tokens[1:4], path, number, 'axis')) * angle_scale
            block['axis_order'] = tokens[4].upper()
        elif key == 'dof':
            dofs = tuple(t.lower() for t in tokens[1:])
            bad = [d for d in dofs if d not in _KNOWN_DOFS]
            if bad:
                raise MotionFileError(path, number, f'unknown dof {bad}; expected some of '
                                                    f'{_KNOWN_DOFS}')
            block['dof'] = dofs
        elif key == 'limits' or key.startswith('('):
            text = ' '.join(tokens[1:] if key == 'limits' else tokens)
            values = _floats(text.replace('(', ' ').replace(')', ' ').split(), path, number,
                             'limits')
            if len(values) != 2:
                raise MotionFileError(path, number, 'limits: expected (min max)')
            block['limits'].append((values[0], values[1]))
        elif key == 'bodymass' or key == 'cofmass':
            pass
        else:
            raise MotionFileError(path, number, f'unknown bone field {key!r}')
    if block is not None:
        raise MotionFileError(path, None, f"bone starting at line {block['line']} has no 'end' "
                                          f'(truncated file?)')
    if not bones:
        raise MotionFileError(path, None, ':bonedata defines no bones')
    return bones


def _parse_hierarchy(path, entries, bones) -> Dict[str, str]:
    parents: Dict[str, str] = {}
    ended = False
    for number, tokens in entries:
        if tokens[0] in ('begin', 'end'):
            ended = ended or tokens[0] == 'end'
            continue
        parent, children = tokens[0], tokens[1:]
        for name in [parent] + children:
            if name != 'root' and name not in bones:
                raise MotionFileError(path, number, f'unknown bone {name!r} in :hierarchy')
        for child in children:
            if child in parents:
                raise MotionFileError(path, number, f'bone {child!r} has two parents')
            parents[child] = parent
    if not ended:
        raise MotionFileError(path, None, ":hierarchy has no 'end' (truncated file?)")
    orphans = [b for b in bones if b not in parents]
    if orphans:
        raise MotionFileError(path, None, f'bones missing from :hierarchy: {orphans}')
    return parents


def read_amc(path, skeleton: AsfSkeleton,
             drop_incomplete_last_frame: bool = False) -> Dict[str, np.ndarray]:
    """
    Parse AMC frames into {bone: (F, dofs) values} ('root' included), file units.

    Angles are returned in degrees.  Every frame must list every bone that
    has dofs exactly once, with as many values as the ASF gives it dofs; a
    file cut short inside its last frame raises, unless
    `drop_incomplete_last_frame` (CMU's 07_12_trim.amc lacks its last ltoes).
    """
    path = Path(path)
    try:
        lines = path.read_text(errors='replace').splitlines()
    except OSError as e:
        raise MotionFileError(path, None, f'cannot read AMC file ({e})')
    dof_counts = {'root': len(skeleton.root_order)}
    dof_counts.update({n: len(b.dofs) for n, b in skeleton.bones.items() if b.dofs})
    expected = len(dof_counts)
    tokens: Dict[str, list] = {name: [] for name in dof_counts}
    line_numbers: Dict[str, list] = {name: [] for name in dof_counts}
    angle_scale = 1.0
    frame_line, frame_seen = None, set()
    num_frames = 0

    def close_frame(at_line):
        if frame_line is not None and len(frame_seen) != expected:
            missing = sorted(set(dof_counts) - frame_seen)
            raise MotionFileError(path, at_line, f'frame starting at line {frame_line} lacks '
                                                 f'bones {missing} (truncated file?)')

    for number, raw in enumerate(lines, start=1):
        parts = raw.split()
        if not parts or parts[0].startswith('#'):
            continue
        head = parts[0]
        if head.startswith(':'):
            if head.upper() == ':RADIANS':
                angle_scale = 180.0 / np.pi
            continue
        if len(parts) == 1 and head.isdigit():
            close_frame(number)
            frame_line, frame_seen = number, set()
            num_frames += 1
            continue
        if frame_line is None:
            raise MotionFileError(path, number, f'expected a frame number, got {raw.strip()!r}')
        count = dof_counts.get(head)
        if count is None:
            what = 'bone without dofs' if head in skeleton.bones else 'unknown bone'
            raise MotionFileError(path, number, f'{what} {head!r}; expected one of '
                                                f'{sorted(dof_counts)}')
        if len(parts) - 1 != count:
            raise MotionFileError(path, number, f'{head}: expected {count} values, '
                                                f'got {len(parts) - 1}')
        if head in frame_seen:
            raise MotionFileError(path, number, f'{head} listed twice in one frame')
        frame_seen.add(head)
        tokens[head].append(parts[1:])
        line_numbers[head].append(number)
    if drop_incomplete_last_frame and frame_line is not None and len(frame_seen) != expected:
        num_frames -= 1
        for name in frame_seen:
            tokens[name].pop()
            line_numbers[name].pop()
    else:
        close_frame(len(lines))
    if num_frames == 0:
        raise MotionFileError(path, None, 'no frames (expected a frame number line)')
    values = {}
    for name, rows in tokens.items():
        try:
            values[name] = np.array(rows, dtype=np.float64)  # (F, dofs)
        except ValueError:
            for row, number in zip(rows, line_numbers[name]):
                _floats(row, path, number, name)
            raise
        if not np.all(np.isfinite(values[name])):
            bad = int(np.argwhere(~np.isfinite(values[name]))[0, 0])
            raise MotionFileError(path, line_numbers[name][bad], f'{name}: non-finite value')
    for name, bone in [('root', None)] + list(skeleton.bones.items()):
        dofs = skeleton.root_order if bone is None else bone.dofs
        if name in values:
            for k, dof in enumerate(dofs):
                if dof in _ROTATION_DOFS:
                    values[name][:, k] *= angle_scale
    return values


def _dof_rotations(dofs: Tuple[str, ...], values: np.ndarray) -> np.ndarray:
    """Rotation (F, 3, 3) of the rotational dofs applied in file order about fixed axes."""
    columns = [k for k, dof in enumerate(dofs) if dof in _ROTATION_DOFS]
    num_frames = values.shape[0]
    if not columns:
        return np.tile(np.eye(3), (num_frames, 1, 1))
    # Fixed axes in file order = intrinsic axes in reverse order; pad to three axes.
    axes = ''.join(dofs[k][1].upper() for k in reversed(columns))
    if len(set(axes)) != len(axes):
        rotation = np.tile(np.eye(3), (num_frames, 1, 1))
        for k in columns:
            angles = np.zeros((num_frames, 3))
            angles[:, 'xyz'.index(dofs[k][1])] = values[:, k]
            rotation = _rotation_from_axis(angles, 'XYZ') @ rotation
        return rotation
    angles = np.zeros((num_frames, 3))
    angles[:, :len(columns)] = values[:, columns[::-1]]
    order = axes + ''.join(a for a in 'XYZ' if a not in axes)
    return kinematics.euler_to_matrix(angles, order)


def global_rotations(skeleton: AsfSkeleton, frames: Dict[str, np.ndarray]
                     ) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """
    Root positions (F, 3) in ASF units and {bone: (F, 3, 3)} global rotations, CMU frame.

    'root' is included among the rotations.
    """
    root_values = frames['root']
    num_frames = root_values.shape[0]
    root_position = np.tile(skeleton.root_position, (num_frames, 1))
    for k, dof in enumerate(skeleton.root_order):
        if dof in ('tx', 'ty', 'tz'):
            root_position[:, 'xyz'.index(dof[1])] += root_values[:, k]
    c_root = _rotation_from_axis(skeleton.root_orientation_deg, skeleton.root_axis)
    rotations = {'root': c_root @ _dof_rotations(skeleton.root_order, root_values) @ c_root.T}
    for name in skeleton.order():
        bone = skeleton.bones[name]
        c = _rotation_from_axis(bone.axis_deg, bone.axis_order)
        parent = rotations[skeleton.parents[name]]
        if name in frames:
            local = c @ _dof_rotations(bone.dofs, frames[name]) @ c.T
            rotations[name] = parent @ local
        else:
            rotations[name] = parent  # no dofs: C @ I @ C^-1 = I
    return root_position, rotations


def own_skeleton_positions(skeleton: AsfSkeleton, frames: Dict[str, np.ndarray]) -> np.ndarray:
    """
    Plain FK on the subject's own ASF skeleton, (F, 31, 3) metres, standard frame.

    Point k is the end of bone cmu_body.OWN_POINT_NAMES[k] (point 0 the root).
    """
    root_position, rotations = global_rotations(skeleton, frames)
    ends = {'root': root_position}
    for name in skeleton.order():
        bone = skeleton.bones[name]
        ends[name] = ends[skeleton.parents[name]] + rotations[name] @ (bone.direction
                                                                       * bone.length)
    missing = [n for n in cmu_body.OWN_POINT_NAMES if n not in ends]
    if missing:
        raise MotionFileError(skeleton.source, None, f'not a CMU skeleton: no bones {missing}')
    points = np.stack([ends[n] for n in cmu_body.OWN_POINT_NAMES], axis=1)  # (F, 31, 3)
    return cmu_body.cmu_points_to_standard(points * skeleton.unit_m)


def retargeted_positions(skeleton: AsfSkeleton, frames: Dict[str, np.ndarray]) -> np.ndarray:
    """Retarget AMC frames onto the standard body, (F, 24, 3) metres, standard frame."""
    root_position, rotations = global_rotations(skeleton, frames)
    missing = [b for b in cmu_body.STANDARD_JOINT_TO_ASF_BONE.values() if b not in rotations]
    if missing:
        raise MotionFileError(skeleton.source, None, f'not a CMU skeleton: no bones '
                                                     f'{sorted(set(missing))}')
    return cmu_body.retarget_cmu(rotations, root_position * skeleton.unit_m)


def _default_asf(amc_path: Path) -> Path:
    entry = cmu_index.lookup(amc_path)
    if entry is not None and entry.asf and entry.asf != 'MISSING':
        return cmu_index.find_index_root(amc_path) / entry.asf
    subject = amc_path.name.split('_')[0]
    return amc_path.parent / f'{subject}.asf'


def read_asf_amc(amc_path, asf_path=None, fps: Optional[float] = None,
                 description: Optional[str] = None,
                 drop_incomplete_last_frame: bool = False) -> Recording:
    """
    Read a CMU AMC trial retargeted onto the standard body.

    `asf_path` defaults to the ASF named in the CMU index, else SS.asf beside
    the AMC (subject 03 has none: pass another subject's ASF).  `fps` and
    `description` default to the CMU index (120 Hz where unknown).  See
    read_amc for `drop_incomplete_last_frame`.
    """
    amc_path = Path(amc_path)
    asf_path = Path(asf_path) if asf_path is not None else _default_asf(amc_path)
    if not asf_path.is_file():
        raise MissingOptionError(amc_path, 'asf_path', f'no ASF skeleton at {asf_path} '
                                                       f"(another subject's ASF will do)")
    skeleton = read_asf(asf_path)
    frames = read_amc(amc_path, skeleton, drop_incomplete_last_frame)
    index_fps, index_description = cmu_index.trial_info(amc_path)
    if fps is not None:
        fps_source = 'given'
    elif index_fps is not None:
        fps, fps_source = index_fps, 'the CMU index'
    else:
        # AMC files carry no rate; CMU recorded most trials at 120 Hz.
        fps, fps_source = 120.0, 'the CMU default for AMC (no index entry)'
    fps = float(fps)
    description = index_description if description is None else description
    try:
        subject, trial = cmu_index.trial_ids(amc_path)
        name = f'cmu/{subject}_{trial}'
    except ValueError:
        subject, name = amc_path.stem.split('_')[0], f'cmu/{amc_path.stem}'
    return Recording(name=name, positions_m=retargeted_positions(skeleton, frames), fps=fps,
                     subject=subject, action=labels.action_from_cmu_description(description),
                     source=str(amc_path), description=description, fps_source=fps_source)
