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

"""The self-describing checkpoint: round trip, metadata and clear errors on bad files."""

import os
from pathlib import Path
import pickle
import subprocess
import sys
import time

from motionte_ros.body import skeleton
from motionte_ros.data.labels import CLASS_NAMES
from motionte_ros.models import checkpoint
from motionte_ros.models import registry
from motionte_ros.models import uncertainty
from motionte_ros.models.classifier import ActionClassifier, ClassifierConfig
import pytest
import torch

torch.set_num_threads(1)

CONFIG = {'input_frames': 10, 'output_frames': 6, 'joint_units': 3, 'limb_units': 4,
          'node_units': 5, 'body_units': 8, 'bottleneck_units': 5, 'upper_units': 12,
          'init': 'xavier'}


def _save(path, **kw):
    torch.manual_seed(0)
    model = registry.build('h_te', CONFIG)
    clf = ActionClassifier(ClassifierConfig(input_units=5, num_classes=len(CLASS_NAMES)))
    checkpoint.save(path, model, fps=60.0, classifier=clf, train_config={'seed': 0},
                    metrics={'best_val_mpjpe_mm': 12.5}, data_fingerprint='abc',
                    data_summary={'splits': {'train': {'windows': 3}}},
                    class_names=CLASS_NAMES, **kw)
    return model.eval(), clf.eval()


def test_round_trip_gives_identical_outputs(tmp_path):
    path = tmp_path / 'm.pt'
    model, clf = _save(path)
    loaded = checkpoint.load(path)
    x = 0.1 * torch.randn(4, 10, skeleton.NUM_JOINTS, 3)
    assert not loaded.model.training
    assert torch.equal(loaded.model(x), model(x))
    feats = loaded.model.features(x)[loaded.classifier_feature]
    assert torch.equal(loaded.classifier(feats), clf(feats))
    assert loaded.model_name == 'h_te' and loaded.fps == 60.0
    assert (loaded.input_frames, loaded.output_frames) == (10, 6)
    assert loaded.joint_names == skeleton.JOINT_NAMES
    assert loaded.class_names == CLASS_NAMES
    assert loaded.metrics['best_val_mpjpe_mm'] == 12.5
    assert loaded.data_fingerprint == 'abc'
    assert loaded.normalisation['units'] == 'metres'
    assert loaded.model_config['joint_units'] == 3
    assert loaded.package_version


def test_file_is_plain_data(tmp_path):
    path = tmp_path / 'm.pt'
    _save(path)
    blob = torch.load(path, map_location='cpu', weights_only=True)
    assert blob['format'] == checkpoint.FORMAT and blob['format_version'] == 1
    assert blob['joint_names'] == list(skeleton.JOINT_NAMES)
    assert all(isinstance(v, torch.Tensor) for v in blob['state_dict'].values())


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(checkpoint.CheckpointError, match='missing.pt: no such checkpoint'):
        checkpoint.load(tmp_path / 'missing.pt')


def test_not_a_checkpoint(tmp_path):
    path = tmp_path / 'weights.pt'
    torch.save(registry.build('h_te', CONFIG).state_dict(), path)  # a bare state_dict
    with pytest.raises(checkpoint.CheckpointError, match='weights.pt: not a motionte'):
        checkpoint.load(path)
    text = tmp_path / 'notes.pt'
    text.write_text('hello')
    with pytest.raises(checkpoint.CheckpointError, match='notes.pt: not a loadable'):
        checkpoint.load(text)


def _edit(tmp_path, change):
    path = tmp_path / 'm.pt'
    _save(path)
    blob = torch.load(path, weights_only=True)
    change(blob)
    torch.save(blob, path)
    return path


def test_mismatched_joint_names(tmp_path):
    path = _edit(tmp_path, lambda b: b['joint_names'].reverse())
    with pytest.raises(checkpoint.CheckpointError, match='joint names differ'):
        checkpoint.load(path)


def test_unknown_model_name(tmp_path):
    path = _edit(tmp_path, lambda b: b.update(model_name='q_te'))
    with pytest.raises(checkpoint.CheckpointError, match="unknown model name 'q_te'"):
        checkpoint.load(path)


def test_shape_mismatch(tmp_path):
    path = _edit(tmp_path, lambda b: b['model_config'].update(joint_units=4))
    with pytest.raises(checkpoint.CheckpointError, match='shape or key mismatch'):
        checkpoint.load(path)


def _nan_weight(blob):
    key = next(iter(blob['state_dict']))
    blob['state_dict'][key].view(-1)[0] = float('nan')


def _huge_layers(blob):  # the weights of the small model, a config of 5,000-unit layers
    blob['model_config'].update(body_units=5000, upper_units=5000, limb_units=5000)


def _huge_frames(blob):
    blob.update(output_frames=20_000)
    blob['model_config'].update(output_frames=20_000)


@pytest.mark.parametrize('change, reason', [
    (lambda b: b.update(fps=-60.0), r'fps = -60.0 is outside \[1, 1000\] Hz'),
    (lambda b: b.update(fps=1e300), r'fps = 1e\+300 is outside'),
    (lambda b: b.update(fps=float('nan')), 'fps = nan is outside'),
    (lambda b: b.update(fps='60'), "fps = '60' is outside"),
    (_nan_weight, 'holds NaN or infinite weights'),
    (lambda b: b['classifier_state']['feature_std'].fill_(float('inf')),
     'classifier_state entry .feature_std. holds NaN or infinite'),
    (_huge_frames, r'output_frames = 20000 is outside \[1, 1000\]'),
    (lambda b: b['model_config'].update(output_frames=20_000), 'disagrees with'),
    (_huge_layers, "weights of model 'h_te' do not fit the config"),
    (lambda b: b['model_config'].update(body_units=10 ** 9), 'is beyond 10,000'),
    (lambda b: b['classifier_config'].update(hidden_units=[5000] * 300), 'at most 256'),
    (lambda b: b['classifier_config'].update(hidden_units=[5000, 5000]),
     'action classifier weights do not fit'),
])
def test_a_checkpoints_own_numbers_are_checked_before_anything_is_built(
        tmp_path, change, reason):
    path = _edit(tmp_path, change)
    start = time.perf_counter()
    with pytest.raises(checkpoint.CheckpointError, match=reason) as error:
        checkpoint.load(path)
    assert str(error.value).startswith(f'{path}: ')  # the file, named
    assert time.perf_counter() - start < 3.0  # (25-44 s and 6.7-9.2 GB before the checks)


def test_newer_format_version(tmp_path):
    path = _edit(tmp_path, lambda b: b.update(format_version=99))
    with pytest.raises(checkpoint.CheckpointError, match='format version 99'):
        checkpoint.load(path)


class _Exploit:
    def __reduce__(self):
        return (os.system, ('touch pwned',))


def test_malicious_pickle_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / 'evil.pt'
    with path.open('wb') as f:
        pickle.dump({'format': checkpoint.FORMAT, 'payload': _Exploit()}, f)
    with pytest.raises(checkpoint.CheckpointError, match='evil.pt: not a plain-data') as raw:
        checkpoint.load(path)
    assert not (tmp_path / 'pwned').exists()
    torch.save({'format': checkpoint.FORMAT, 'payload': _Exploit()}, tmp_path / 'evil2.pt')
    assert not (tmp_path / 'pwned').exists()  # torch.save itself ran nothing
    with pytest.raises(checkpoint.CheckpointError, match='evil2.pt: not a plain-data') as saved:
        checkpoint.load(tmp_path / 'evil2.pt')
    assert not (tmp_path / 'pwned').exists()
    # The package's own one line, never torch's advice to turn weights_only off.
    for error in (raw.value, saved.value):
        message = str(error)
        assert '\n' not in message and 'weights_only' not in message
        assert 'trusted source' not in message and 'checkpoint.save' in message
    assert 'posix.system' in str(saved.value) or 'os.system' in str(saved.value)
    garbage = tmp_path / 'garbage.pt'
    garbage.write_bytes(b'PK\x03\x04 not really a zip file')
    with pytest.raises(checkpoint.CheckpointError, match='garbage.pt: not a loadable') as bad:
        checkpoint.load(garbage)
    assert '\n' not in str(bad.value) and 'weights_only' not in str(bad.value)


def test_checkpoint_without_classifier(tmp_path):
    path = tmp_path / 'm.pt'
    checkpoint.save(path, registry.build('s_te', {'input_frames': 10, 'output_frames': 6,
                                                  'hidden_units': (8,),
                                                  'bottleneck_units': 4, 'upper_units': 8}),
                    fps=50.0)
    loaded = checkpoint.load(path)
    assert loaded.classifier is None and loaded.model_name == 's_te' and loaded.fps == 50.0


def test_checkpoint_holds_the_class_names_it_was_given(tmp_path):
    model = registry.build('h_te', CONFIG)
    clf = ActionClassifier(ClassifierConfig(input_units=5, num_classes=2))
    with pytest.raises(ValueError, match='2 classes but 0 class names'):
        checkpoint.save(tmp_path / 'm.pt', model, fps=60.0, classifier=clf)
    checkpoint.save(tmp_path / 'm.pt', model, fps=60.0, classifier=clf, class_names=('a', 'b'))
    assert checkpoint.load(tmp_path / 'm.pt').class_names == ('a', 'b')


def test_the_shipped_model_is_chosen_for_the_input(tmp_path, monkeypatch):
    from motionte_ros import paths
    models = tmp_path / 'share' / 'motionte_ros' / 'models'
    models.mkdir(parents=True)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    (models / 'h_te_tracker.pt').write_bytes(b'')
    assert paths.shipped_model(tracker=True) == models / 'h_te_tracker.pt'
    assert paths.shipped_model() == models / 'h_te_tracker.pt'   # the only one there
    (models / 'h_te_cmu.pt').write_bytes(b'')
    assert paths.shipped_model() == models / 'h_te_cmu.pt'
    assert paths.shipped_model(tracker=True) == models / 'h_te_tracker.pt'
    (models / 'h_te_tracker.pt').unlink()
    assert paths.shipped_model(tracker=True) == models / 'h_te_cmu.pt'   # no tracker model
    from motionte_ros.ros.predictor_node import default_model_path
    (models / 'h_te_tracker.pt').write_bytes(b'')
    assert default_model_path('standard') == models / 'h_te_cmu.pt'
    assert default_model_path('kinect_v2') == models / 'h_te_tracker.pt'
    assert default_model_path('azure_kinect') == models / 'h_te_tracker.pt'


@pytest.mark.parametrize('name', ['h_te_cmu.pt', 'h_te_tracker.pt'])
def test_shipped_model_describes_itself(name):
    path = Path(__file__).resolve().parents[1] / 'models' / name
    if not path.is_file():
        pytest.skip(f'{path} is not there')
    loaded = checkpoint.load(path)
    assert loaded.model_name == 'h_te' and loaded.fps == 60.0
    # The modern recipe observes the last 10 frames (docs/models.md) and predicts 100.
    assert (loaded.input_frames, loaded.output_frames) == (10, 100)
    # The classifier of `motionte classifier`: classes the data supports, calibrated, unknown.
    clf = loaded.classifier.config
    assert set(loaded.class_names) < set(CLASS_NAMES) and clf.class_names == loaded.class_names
    assert clf.unknown_label == 'unknown' and 0 < clf.unknown_threshold < 1
    assert clf.temperature > 0 and loaded.metrics['classifier']['test_other_unknown_rate'] >= 0.8
    assert uncertainty.interval_multipliers(loaded.extra, 8) is not None
    # The learned pelvis trajectory (motionte trajectory), the Predictor's default root motion.
    from motionte_ros.models import trajectory
    model = trajectory.of_checkpoint(loaded)
    assert model is not None and model.output_frames == 100 and model.config.input_frames <= 10
    assert model.sigma_m.shape == (100, 3) and 0 < model.sigma_m[4, 0] < model.sigma_m[59, 0]
    assert path.stat().st_size < 20 * 1024 * 1024
    x = torch.zeros(1, 10, skeleton.NUM_JOINTS, 3)
    assert loaded.model(x).shape == (1, 100, skeleton.NUM_JOINTS, 3)


def test_loading_keeps_torch_compiler_out_of_memory(tmp_path):
    # The shape check builds each model on the meta device; an op whose meta kernel is
    # torch's Python reference imports torch._dynamo (sympy, triton): 180 MB the node kept.
    _save(tmp_path / 'tiny.pt')
    shipped = sorted((Path(__file__).resolve().parents[1] / 'models').glob('*.pt'))
    code = ('import sys, torch\n'
            'from motionte_ros.models import checkpoint, registry\n'
            'for path in sys.argv[1:]:\n'
            '    checkpoint.load(path)\n'
            'for name in registry.MODELS:\n'
            '    with torch.device("meta"):\n'
            '        registry.build(name, {})\n'
            'print(sorted(m for m in sys.modules if m.startswith(("torch._dynamo", "sympy"))))')
    done = subprocess.run([sys.executable, '-c', code, str(tmp_path / 'tiny.pt')]
                          + [str(p) for p in shipped], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == '[]'


def test_tiny_checkpoint_fixture_is_a_trained_h_te(tiny_checkpoint):
    loaded = checkpoint.load(tiny_checkpoint)
    assert loaded.model_name == 'h_te' and loaded.classifier is not None
    assert loaded.metrics['epochs_run'] == 3 and loaded.data_fingerprint.startswith('synthetic')
