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

"""A user's mistake ends every `motionte` command with one line and exit status 2."""

import json
from pathlib import Path
import subprocess
import sys

from motionte_ros import cli
import pytest
from test_demo import long_amc

FIXTURES = Path(__file__).resolve().parent / 'fixtures'


@pytest.fixture(scope='module')
def bad(tmp_path_factory):
    """Write the wrong inputs: empty folder, broken and unknown-key YAML, non-checkpoints."""
    root = tmp_path_factory.mktemp('bad')
    (root / 'empty').mkdir()
    (root / 'broken.yaml').write_text('a: [1\n')
    (root / 'unknown.yaml').write_text('nonsense_key: 1\n')
    (root / 'text.pt').write_text('hello\n')
    (root / 'three.txt').write_text('1,2,3\n')
    (root / 'bad.bvh').write_text('HIERARCHY\nROOT Hips\n')
    return root


# (argv with {bad} for the folder above, what the one line must say)
CASES = [
    ('data build --config {bad}/missing.yaml', 'missing.yaml'),
    ('data build --config {bad}/unknown.yaml', 'unknown keys'),
    ('data show --config {bad}/broken.yaml', 'broken.yaml'),
    ('train --config {bad}/missing.yaml', 'missing.yaml'),
    ('train --config {bad}/unknown.yaml', 'unknown keys'),
    ('evaluate --checkpoint {bad}/missing.pt', 'no such checkpoint'),
    ('evaluate --checkpoint {bad}/text.pt', 'text.pt'),
    ('evaluate --checkpoint {bad}/text.pt --config {bad}/unknown.yaml', 'unknown keys'),
    ('evaluate --checkpoint {ckpt} --data {bad}/empty', 'no CMU index'),
    ('evaluate --checkpoint {ckpt} --data {bad}/nowhere', '--data'),
    ('benchmark ours --checkpoint {bad}/text.pt', 'text.pt'),
    ('benchmark cmu --data {bad}/empty', 'no CMU exp-map benchmark'),
    ('benchmark cmu --config {bad}/unknown.yaml', 'unknown keys'),
    ('benchmark h36m --data {bad}/empty', 'no Human3.6M file under'),
    ('benchmark h36m --config {bad}/broken.yaml', 'broken.yaml'),
    ('bag export {bad}/three.txt --out {bad}/o1', 'comma-separated values'),
    ('bag export {bad}/bad.bvh --out {bad}/o2', 'bad.bvh'),
    ('bag export {bad}/missing.bvh --out {bad}/o3', 'missing.bvh'),
    ('bag info {bad}/empty', 'not a rosbag2 folder'),
    ('represent classify --config {bad}/unknown.yaml', 'unknown.yaml'),
    ('represent limbs --checkpoint {bad}/text.pt', 'text.pt'),
    ('represent pictures --checkpoint {bad}/text.pt --out {bad}/pics', 'text.pt'),
    ('represent finetune --checkpoint {bad}/missing.pt', 'missing.pt'),
    ('represent calibrate --checkpoint {bad}/text.pt', 'text.pt'),
    ('classifier --checkpoint {bad}/text.pt', 'text.pt'),
    ('classifier --checkpoint {ckpt} --config {bad}/unknown.yaml', 'unknown keys'),
    ('trajectory --checkpoint {bad}/text.pt', 'text.pt'),
    ('trajectory --checkpoint {ckpt} --data {bad}/nowhere', '--data'),
]


def one_line_error(capsys, argv):
    """Run `motionte argv` in-process; return its exit status and the lines on stderr."""
    code = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


@pytest.mark.parametrize('command,says', CASES, ids=[c for c, _ in CASES])
def test_a_mistake_is_one_line_and_exit_status_2(bad, tiny_checkpoint, capsys, command, says):
    argv = command.format(bad=bad, ckpt=tiny_checkpoint).split()
    code, err = one_line_error(capsys, argv)
    assert code == 2, err
    assert len(err) == 1, err
    prog = 'motionte ' + argv[0]
    assert err[0].startswith(prog) and says in err[0], err


def test_every_subcommand_has_a_case():
    covered = {c.split()[0] for c, _ in CASES}
    assert covered == set(cli.COMMANDS)


def test_no_traceback_from_the_installed_command(bad):
    # The real entry point, in its own process: nothing but the one line.
    done = subprocess.run([sys.executable, '-m', 'motionte_ros.cli', 'bag', 'export',
                           str(bad / 'three.txt'), '--out', str(bad / 'o9')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert 'Traceback' not in done.stderr and len(done.stderr.strip().splitlines()) == 1


def data_root_of_subject(folder: Path, subject: str = '16') -> Path:
    """Write a data root with one 4 s AMC trial of `subject` (no standard CMU subject)."""
    asfamc = folder / 'cmu' / 'asfamc' / subject
    asfamc.mkdir(parents=True)
    (asfamc / f'{subject}.asf').write_bytes((FIXTURES / 'cmu' / 'asfamc' / '07' /
                                             '07.asf').read_bytes())
    amc = long_amc(asfamc, f'{subject}_01.amc')
    header = (FIXTURES / 'cmu' / 'INDEX.tsv').read_text().splitlines()[0]
    row = {'file': f'asfamc/{subject}/{amc.name}', 'subject': subject, 'trial': '01',
           'frames': '480', 'description': 'walk', 'format': 'amc', 'fps': '120',
           'asf': f'asfamc/{subject}/{subject}.asf', 'valid': 'True'}
    cells = [row.get(name, '') for name in header.split('\t')]
    (folder / 'cmu' / 'INDEX.tsv').write_text(header + '\n' + '\t'.join(cells) + '\n')
    return folder


def test_evaluate_on_a_data_root_of_other_subjects(tmp_path, monkeypatch, capsys,
                                                   shipped_shape_checkpoint):
    monkeypatch.setenv('MOTIONTE_CACHE', str(tmp_path / 'cache'))
    root = data_root_of_subject(tmp_path / 'data')
    base = ['evaluate', '--checkpoint', str(shipped_shape_checkpoint), '--data', str(root)]
    # Subject 16 is in no configured split: all of it would train, none score.
    code, err = one_line_error(capsys, base)
    assert code == 2 and len(err) == 1, err
    assert 'no test windows: no subject found is in it' in err[0]
    assert 'Subjects found in' in err[0] and '16 (train: 16; val: none; test: none)' in err[0]
    assert "test_subjects ['02', '05', '09', '131']" in err[0] and '--test-subjects' in err[0]
    # Named as the test subject, it scores (4 s at 60 Hz: 5 windows of 100 + 100 frames).
    out = tmp_path / 'eval.json'
    assert cli.main(base + ['--test-subjects', '16', '--json', str(out)]) == 0
    assert 'test subjects 16 of' in capsys.readouterr().out
    results = json.loads(out.read_text())
    assert results['subjects'] == ['16'] and results['windows'] == 5
    assert results['windows_per_action'] == {'walking': 5}
    # The cmu/ folder itself is taken as its data root.
    assert cli.main(base[:-1] + [str(root / 'cmu'), '--test-subjects', '16']) == 0
    capsys.readouterr()


def test_evaluate_on_a_split_whose_trials_are_all_too_short(tmp_path, monkeypatch, capsys,
                                                            shipped_shape_checkpoint):
    monkeypatch.setenv('MOTIONTE_CACHE', str(tmp_path / 'cache'))
    code, err = one_line_error(capsys, [
        'evaluate', '--checkpoint', str(shipped_shape_checkpoint), '--data', str(FIXTURES),
        '--test-subjects', '07'])
    # 07_03 is 1 s (60 frames at 60 Hz) and 35_17 0.5 s: no trial fits a window pair.
    assert code == 2 and len(err) == 1, err
    assert 'no CMU trial is long enough' in err[0] and 'subjects found: 07, 35' in err[0]
