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
The self-describing checkpoint: one file holds everything needed to use a model.

A checkpoint is a plain dict of plain Python values and tensors, loaded with
`torch.load(..., weights_only=True)`, so a file can never run code.  Besides
the weights it holds the model's name and config, the joint order, the frame
rate, the normalisation, the class names with the action classifier, the
training config, the metrics and where the training data came from.
"""

from dataclasses import dataclass, field
import importlib.metadata
import json
import math
from pathlib import Path
import pickle
import re
from typing import Any, Callable, Dict, Optional, Sequence, Tuple
import xml.etree.ElementTree as ElementTree

from motionte_ros import paths
from motionte_ros.body import skeleton
from motionte_ros.config import from_dict, to_dict
from motionte_ros.models import registry
from motionte_ros.models.classifier import ActionClassifier, ClassifierConfig
import torch
from torch import nn

FORMAT = 'motionte_checkpoint'
FORMAT_VERSION = 1

# How the model's inputs and outputs are normalised (the predictor applies it).
NORMALISATION: Dict[str, str] = {
    'root': 'root (pelvis) position subtracted from every joint, per frame',
    'mean_pose': "the trial's mean root-relative pose subtracted",
    'rotation': 'global rotation kept (not removed)',
    'units': 'metres',
    'frame': 'right-handed, Z up; rest pose faces +X, left is +Y',
}


# A checkpoint's own numbers are checked against these before anything is built.
FPS_RANGE_HZ = (1.0, 1000.0)   # the frame rate a model was trained at
MAX_FRAMES = 1000              # input and output frames of one window
MAX_CONFIG_INT = 10_000        # any integer of a model or classifier config (units, blocks)
MAX_CONFIG_ENTRIES = 256       # entries of any list in a config


class CheckpointError(ValueError):
    """A checkpoint file that is missing or cannot be used: names the file and the problem."""

    def __init__(self, path, problem: str):
        super().__init__(f'{path}: {problem}')
        self.path = path


@dataclass
class LoadedCheckpoint:
    """A loaded checkpoint: the model in eval mode on CPU and its description."""

    path: Path
    model: nn.Module                  # eval mode, CPU
    model_name: str                   # registry name, e.g. 'h_te'
    model_config: Dict[str, Any]
    joint_names: Tuple[str, ...]
    fps: float                        # frame rate the model was trained at
    input_frames: int                 # frames of one input window
    output_frames: int                # frames predicted
    normalisation: Dict[str, str]
    class_names: Tuple[str, ...]
    classifier: Optional[ActionClassifier]  # eval mode, or None when not trained
    classifier_feature: str           # encoder feature the classifier reads
    train_config: Dict[str, Any] = field(default_factory=dict)
    metrics: Dict[str, Any] = field(default_factory=dict)
    data_fingerprint: str = ''
    data_summary: Dict[str, Any] = field(default_factory=dict)
    package_version: str = ''
    extra: Dict[str, Any] = field(default_factory=dict)  # e.g. history, MC-dropout calibration


def package_version() -> str:
    """Return the package version (installed metadata, else package.xml, else 'unknown')."""
    try:
        return importlib.metadata.version('motionte_ros')
    except importlib.metadata.PackageNotFoundError:
        pass
    xml = paths.find_file('package.xml')
    if xml is not None:
        return ElementTree.parse(xml).getroot().findtext('version') or 'unknown'
    return 'unknown'


def plain(value):
    """Return `value` as JSON-like plain Python (tuples become lists, numpy scalars numbers)."""
    return json.loads(json.dumps(value, default=lambda v: v.item() if hasattr(v, 'item')
                                 else str(v)))


def save(path, model: nn.Module, fps: float, classifier: Optional[ActionClassifier] = None,
         train_config: Optional[Dict[str, Any]] = None, metrics: Optional[Dict] = None,
         data_fingerprint: str = '', data_summary: Optional[Dict] = None,
         extra: Optional[Dict[str, Any]] = None, class_names: Sequence[str] = ()) -> Path:
    """
    Write a self-describing checkpoint of `model` (and classifier) to `path`.

    `class_names` are the classifier's classes when its config names none (the
    checkpoint holds its own names; the caller passes the data's).
    """
    path = Path(path)
    names = list((classifier.config.class_names if classifier else ()) or class_names)
    if classifier is not None and len(names) != classifier.config.num_classes:
        raise ValueError(f'{path}: the classifier has {classifier.config.num_classes} classes '
                         f'but {len(names)} class names were given (pass class_names)')
    name = registry.name_of(model)
    blob = {
        'format': FORMAT,
        'format_version': FORMAT_VERSION,
        'model_name': name,
        'model_config': plain(registry.config_dict(model)),
        'state_dict': {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        'joint_names': list(skeleton.JOINT_NAMES),
        'fps': float(fps),
        'input_frames': int(model.input_frames),
        'output_frames': int(model.output_frames),
        'normalisation': dict(NORMALISATION),
        'class_names': names,
        'classifier_config': plain(to_dict(classifier.config)) if classifier else None,
        'classifier_state': ({k: v.detach().cpu().clone()
                              for k, v in classifier.state_dict().items()}
                             if classifier else None),
        'train_config': plain(train_config or {}),
        'metrics': plain(metrics or {}),
        'data_fingerprint': str(data_fingerprint),
        'data_summary': plain(data_summary or {}),
        'package_version': package_version(),
        'extra': plain(extra or {}),
    }
    return write_raw(blob, path, check=False)


def write_raw(blob: Dict[str, Any], path, check: bool = True) -> Path:
    """Write a checkpoint dict to `path` atomically (check: that it loads); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + '.tmp')
    torch.save(blob, tmp)
    tmp.replace(path)  # never leave a half-written checkpoint behind
    if check:
        load(path)
    return path


def read_raw(path) -> Dict[str, Any]:
    """Return the checkpoint dict of `path` after checking it is a motionte checkpoint."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(path, 'no such checkpoint file')
    try:
        blob = torch.load(path, map_location='cpu', weights_only=True)
    except pickle.UnpicklingError as e:  # weights_only refused an object: never run it
        raise CheckpointError(path, _refused_objects(str(e))) from None
    except Exception as e:  # noqa: B902 - any failure of an untrusted file is the same error
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise CheckpointError(path, f'not a loadable checkpoint file ({first[:200]})') from None
    if not isinstance(blob, dict) or blob.get('format') != FORMAT:
        raise CheckpointError(path, f'not a motionte checkpoint (no format={FORMAT!r} entry)')
    version = blob.get('format_version')
    if version != FORMAT_VERSION:
        raise CheckpointError(path, f'checkpoint format version {version!r}, this package '
                              f'reads version {FORMAT_VERSION}')
    missing = sorted({'model_name', 'model_config', 'state_dict', 'joint_names', 'fps',
                      'input_frames', 'output_frames', 'class_names'} - set(blob))
    if missing:
        raise CheckpointError(path, f'checkpoint lacks entries {missing}')
    return blob


def _refused_objects(torch_message: str) -> str:
    """Return the package's reason for a file that holds pickled objects, not plain data."""
    found = re.search(r'GLOBAL ([\w.]+)', torch_message)
    what = f' ({found.group(1)})' if found else ''
    return (f'not a plain-data checkpoint: it holds pickled Python objects{what}, which '
            'this package never loads (files are data, not code); make the checkpoint with '
            'motionte_ros.models.checkpoint.save (motionte train)')


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check_config(path, what: str, value, where: str = '') -> None:
    """Raise CheckpointError if a config holds an integer, float or list beyond the bounds."""
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, (list, tuple)):
        items = enumerate(value)
    else:
        if _is_int(value) and not -MAX_CONFIG_INT <= value <= MAX_CONFIG_INT:
            raise CheckpointError(path, f'{what} {where} = {value} is beyond '
                                  f'{MAX_CONFIG_INT:,} (a layer or block count this large '
                                  'is not a model this package runs)')
        if isinstance(value, float) and not math.isfinite(value):
            raise CheckpointError(path, f'{what} {where} = {value} is not finite')
        return
    if len(value) > MAX_CONFIG_ENTRIES:
        raise CheckpointError(path, f'{what} {where} has {len(value)} entries (at most '
                              f'{MAX_CONFIG_ENTRIES})')
    for key, entry in items:
        _check_config(path, what, entry, f'{where}[{key!r}]' if where else str(key))


def _check_numbers(path, blob: Dict[str, Any]) -> None:
    """Raise CheckpointError if fps, the frame counts or a config number is out of bounds."""
    fps = blob['fps']
    low, high = FPS_RANGE_HZ
    if not (isinstance(fps, (int, float)) and not isinstance(fps, bool)
            and math.isfinite(fps) and low <= fps <= high):
        raise CheckpointError(path, f'fps = {fps!r} is outside [{low:g}, {high:g}] Hz')
    for key in ('input_frames', 'output_frames'):
        frames = blob[key]
        if not (_is_int(frames) and 1 <= frames <= MAX_FRAMES):
            raise CheckpointError(path, f'{key} = {frames!r} is outside [1, {MAX_FRAMES}]')
        declared = blob['model_config'].get(key, frames) if isinstance(
            blob['model_config'], dict) else frames
        if declared != frames:
            raise CheckpointError(path, f'model_config {key} = {declared!r} disagrees with '
                                  f"the checkpoint's {key} = {frames}")
    for key in ('model_config', 'classifier_config'):
        if not isinstance(blob.get(key) or {}, dict):
            raise CheckpointError(path, f'{key} is not a dict')
        _check_config(path, key, blob.get(key) or {})


def _check_weights(path, what: str, state) -> None:
    """Raise CheckpointError unless `state` maps names to tensors of finite numbers."""
    if not isinstance(state, dict):
        raise CheckpointError(path, f'{what} is not a dict of tensors')
    for key, tensor in state.items():
        if not isinstance(tensor, torch.Tensor):
            raise CheckpointError(path, f'{what} entry {str(key)[:64]!r} is not a tensor')
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise CheckpointError(path, f'{what} entry {str(key)[:64]!r} holds NaN or '
                                  'infinite weights')


def _check_shapes(path, what: str, make: Callable[[], nn.Module], state) -> None:
    """
    Raise CheckpointError unless `state` has the tensors of the module `make` builds.

    `make` runs on the meta device (shapes only, nothing allocated), so a config
    declaring layers far larger than the file's weights is refused before any
    real build.
    """
    with torch.device('meta'):
        expected = {k: tuple(v.shape) for k, v in make().state_dict().items()}
    got = {k: tuple(v.shape) for k, v in state.items()}
    if expected != got:
        wrong = sorted(set(expected) ^ set(got)) or sorted(
            k for k in expected if expected[k] != got[k])
        shown = [f'{k}: {got.get(k)} != {expected.get(k)}' for k in wrong[:3]]
        raise CheckpointError(path, f'{what} do not fit the config (shape or key mismatch, '
                              f'file vs config: {shown}); the config declares '
                              f'{sum(math.prod(s) for s in expected.values()):,} numbers, '
                              f'the file holds {sum(math.prod(s) for s in got.values()):,}')


def load(path) -> LoadedCheckpoint:
    """Load a checkpoint file into a LoadedCheckpoint (model in eval mode on CPU)."""
    path = Path(path)
    blob = read_raw(path)
    joints = tuple(blob['joint_names'])
    if joints != skeleton.JOINT_NAMES:
        diff = [f'{i}: {a!r} != {b!r}' for i, (a, b) in
                enumerate(zip(joints, skeleton.JOINT_NAMES)) if a != b]
        raise CheckpointError(path, f'joint names differ from the standard body '
                              f'({len(joints)} vs {skeleton.NUM_JOINTS} joints; '
                              f'{diff[:3]})')
    name = blob['model_name']
    if name not in registry.MODELS:
        raise CheckpointError(path, f'unknown model name {name!r}; this package knows '
                              f'{sorted(registry.MODELS)}')
    _check_numbers(path, blob)
    _check_weights(path, 'state_dict', blob['state_dict'])
    try:
        _check_shapes(path, f'weights of model {name!r}',
                      lambda: registry.build(name, blob['model_config']), blob['state_dict'])
        model = registry.build(name, blob['model_config'])
    except (ValueError, TypeError, AssertionError) as e:
        if isinstance(e, CheckpointError):
            raise
        raise CheckpointError(path, f'bad config for model {name!r}: {e}') from e
    try:
        model.load_state_dict(blob['state_dict'], strict=True)
    except RuntimeError as e:
        raise CheckpointError(path, f'weights do not fit model {name!r} '
                              f'(shape or key mismatch): {e}') from e
    if (model.input_frames, model.output_frames) != (blob['input_frames'],
                                                     blob['output_frames']):
        raise CheckpointError(path, f"input/output frames {blob['input_frames']}/"
                              f"{blob['output_frames']} disagree with the model config")
    class_names = tuple(blob['class_names'])
    classifier = None
    feature = ''
    if blob.get('classifier_state') is not None:
        _check_weights(path, 'classifier_state', blob['classifier_state'])
        try:
            config = from_dict(ClassifierConfig, blob['classifier_config'])
            _check_shapes(path, 'action classifier weights', lambda: ActionClassifier(config),
                          blob['classifier_state'])
            classifier = ActionClassifier(config)
            classifier.load_state_dict(blob['classifier_state'], strict=True)
        except (ValueError, TypeError, RuntimeError) as e:
            if isinstance(e, CheckpointError):
                raise
            raise CheckpointError(path, f'bad action classifier: {e}') from e
        if config.num_classes != len(class_names) or (
                config.class_names and tuple(config.class_names) != class_names):
            raise CheckpointError(path, f'classifier has {config.num_classes} outputs '
                                  f'{tuple(config.class_names) or ""} but class names '
                                  f'{class_names}')
        classifier.eval()
        feature = config.feature
    return LoadedCheckpoint(
        path=path, model=model.eval(), model_name=name, model_config=blob['model_config'],
        joint_names=joints, fps=float(blob['fps']), input_frames=int(blob['input_frames']),
        output_frames=int(blob['output_frames']),
        normalisation=dict(blob.get('normalisation') or {}), class_names=class_names,
        classifier=classifier, classifier_feature=feature,
        train_config=blob.get('train_config') or {}, metrics=blob.get('metrics') or {},
        data_fingerprint=blob.get('data_fingerprint', ''),
        data_summary=blob.get('data_summary') or {},
        package_version=blob.get('package_version', ''),
        extra=blob.get('extra') or {})
