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
Every command the docs show with the shipped model runs, with the shipped model's shapes.

The commands are read from the code blocks of README.md and docs/**/*.md; each
runs as written except that the shipped checkpoint (and any other checkpoint
it names) is a tiny H-TE that, like the shipped one, observes 10 frames and
forecasts 100; the data is a small data root written here; the configs are
the repository's own with their sizes shrunk; outputs go to a temporary
folder.  A doc command of a kind this test cannot run fails it.
"""

from pathlib import Path
import re
import shlex
import subprocess
import sys

from motionte_ros import cli
import pytest
from test_benchmarks import write_h36m
from test_demo import long_amc
import yaml

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / 'fixtures'
SHIPPED = ('models/h_te_cmu.pt', 'models/h_te_tracker.pt')  # mocap, camera trackers
# Sizes that make each experiment seconds long; only keys a config already has change.
SMALL = {'epochs': 1, 'max_train_steps_per_class': 20, 'dsae_max_clips': 200,
         'sta_windows': 40, 'sta_units': 2, 'gpfa_iterations': 2, 'latent_max_seconds': 3.0,
         'time_budget_s': 30, 'max_train_windows': 200, 'windows_per_action': 20,
         'num_samples': [2, 4], 'include_expmap': False, 'classifier_epochs': 1,
         'test_seconds': 2.0, 'cross_windows_per_action': 4, 'windows_per_subaction': 8,
         'batch_size': 16, 'fit_sources': ['val']}  # the small data root has no exp-map files
# (subject, description) of the written data root: train 02, validation 35, test 05.
TRIALS = [('02', 'walk'), ('02', 'walk'), ('02', 'run/jog'), ('02', 'run/jog'),
          ('02', 'jump'), ('02', 'jump'), ('02', 'dance'), ('02', 'dance'),
          ('35', 'walk'), ('35', 'run/jog'), ('05', 'walk'), ('05', 'dance'), ('05', 'jump')]
SPLITS = {'val_subjects': ['35'], 'test_subjects': ['05']}
SHORTER = {'--repeats': '2', '--duration-s': '4'}


def doc_commands():
    """Return every command of a docs code block that names a shipped model, joined."""
    found = []
    for page in [REPO / 'README.md'] + sorted((REPO / 'docs').rglob('*.md')):
        for block in re.findall(r'```[a-z]*\n(.*?)```', page.read_text(), re.S):
            for command in block.replace('\\\n', ' ').splitlines():
                command = command.split('  #')[0].strip()
                shipped = any(model in command for model in SHIPPED)
                if shipped and re.match(r'(motionte|python|scripts/)', command):
                    found.append((str(page.relative_to(REPO)), command))
    return found


def write_data_root(folder: Path) -> Path:
    """Write a CMU data root of 4 s AMC trials (no two alike) under the TRIALS subjects."""
    header = (FIXTURES / 'cmu' / 'INDEX.tsv').read_text().splitlines()[0]
    rows = [header]
    for k, (subject, description) in enumerate(TRIALS, start=1):
        asfamc = folder / 'cmu' / 'asfamc' / subject
        asfamc.mkdir(parents=True, exist_ok=True)
        (asfamc / f'{subject}.asf').write_bytes(
            (FIXTURES / 'cmu' / 'asfamc' / '07' / '07.asf').read_bytes())
        amc = long_amc(asfamc, f'{subject}_{k:02d}.amc', shift_frames=7 * k)
        row = {'file': f'asfamc/{subject}/{amc.name}', 'subject': subject,
               'trial': f'{k:02d}', 'frames': '480', 'description': description,
               'format': 'amc', 'fps': '120', 'asf': f'asfamc/{subject}/{subject}.asf',
               'valid': 'True'}
        rows.append('\t'.join(row.get(name, '') for name in header.split('\t')))
    (folder / 'cmu' / 'INDEX.tsv').write_text('\n'.join(rows) + '\n')
    return folder


def _shrink(values, data):
    """Return a config dict with SMALL sizes and every `data` section pointed at `data`."""
    if isinstance(values, dict):
        out = {}
        for key, value in values.items():
            if key == 'data' and isinstance(value, dict):
                out[key] = {**value, **data}
            elif key in SMALL:
                out[key] = SMALL[key]
            else:
                out[key] = _shrink(value, data)
        return out
    if isinstance(values, list):
        return [_shrink(v, data) for v in values]
    return values


class Rewriter:
    """Turn a doc command into one that runs here on small inputs."""

    def __init__(self, tmp: Path, checkpoint: Path):
        self.tmp, self.checkpoint = tmp, checkpoint
        self.cmu_root = write_data_root(tmp / 'data')
        self.h36m_root = write_h36m(tmp / 'h36m', ('S1', 'S5'), ('walking', 'eating'))
        self.data = {'data_root': str(self.cmu_root), 'cache_dir': str(tmp / 'cache'),
                     **SPLITS}
        self.count = 0

    def config(self, name: str) -> str:
        """Return a shrunk copy of config/NAME pointed at the small data."""
        values = yaml.safe_load((REPO / name).read_text())
        small = _shrink(values, self.data)
        if Path(name).name == 'bench_h36m.yaml':
            small.update(data=str(self.h36m_root), train_subjects=['S1'], models=[],
                         actions=['walking', 'eating'], cross_subjects=['S1', 'S5'],
                         save_dir='')
        elif 'data' in small and not isinstance(values.get('data'), dict):
            small['data'] = self.data
        path = self.tmp / 'config' / Path(name).name
        path.parent.mkdir(exist_ok=True)
        path.write_text(yaml.safe_dump(small))
        return str(path)

    def output(self, name: str) -> str:
        self.count += 1
        return str(self.tmp / 'out' / f'{self.count}_{Path(name).name}')

    def __call__(self, argv):
        out, flag = [], ''
        for token in argv:
            if token.startswith('--'):
                flag = token
                out.append(token)
                continue
            if flag == '--config':
                token = self.config(token)
            elif flag == '--output' or flag in ('--out', '--json', '--png', '--out-dir'):
                token = self.output(token)
            elif flag in SHORTER:
                token = SHORTER[flag]
            elif token.endswith('.pt'):
                token = str(self.checkpoint)
            elif flag == '--data':
                token = str(self.h36m_root if 'h36m' in argv else self.cmu_root)
            elif flag == '--kinect':
                token = str(FIXTURES / 'kinect_v2' / 'laban')
            elif flag == '--test-subjects':
                if token == argv[argv.index('--test-subjects') + 1]:
                    token = SPLITS['test_subjects'][0]
                else:
                    continue
            out.append(token)
        return out


def test_the_docs_show_commands_with_the_shipped_model():
    kinds = {' '.join(shlex.split(c)[:3 if c.startswith('motionte represent') else 2])
             for _, c in doc_commands()}
    assert {'motionte evaluate', 'motionte represent pictures'} <= kinds, kinds


@pytest.mark.slow
def test_every_doc_command_with_the_shipped_model_runs(tmp_path, shipped_shape_checkpoint,
                                                       monkeypatch, capsys):
    from motionte_ros.models import checkpoint
    loaded = checkpoint.load(shipped_shape_checkpoint)
    assert (loaded.input_frames, loaded.output_frames) == (10, 100)
    monkeypatch.chdir(tmp_path)
    rewrite = Rewriter(tmp_path, shipped_shape_checkpoint)
    ran = []
    for page, command in doc_commands():
        argv = shlex.split(command)
        if argv[0] == 'motionte':
            code = cli.main(rewrite(argv[1:]))
            printed = capsys.readouterr()
            assert code == 0, f'{page}: {command}\n{printed.out[-2000:]}\n{printed.err[-2000:]}'
        elif argv[0] == 'scripts/demo.sh':
            from motionte_ros.tools import demo
            code = demo.main(rewrite(argv[1:]))
            printed = capsys.readouterr()
            assert code == 0, f'{page}: {command}\n{printed.out[-2000:]}'
        elif argv[0] == 'python' and argv[1].startswith('bench/'):
            done = subprocess.run([sys.executable, str(REPO / argv[1])] + rewrite(argv[2:]),
                                  capture_output=True, text=True, timeout=300)
            assert done.returncode == 0, f'{page}: {command}\n{done.stderr[-2000:]}'
        else:
            pytest.fail(f'{page}: no way to run {command!r} here; add one to this test')
        ran.append(command)
    assert len(ran) >= 8, ran
