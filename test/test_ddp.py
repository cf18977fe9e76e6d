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

"""DistributedDataParallel on CPU: two torchrun ranks keep identical replicas."""

import os
from pathlib import Path
import subprocess
import sys

from motionte_ros.models import registry
from motionte_ros.training.tiny import tiny_train_config
import torch

torch.set_num_threads(1)
REPO = Path(__file__).resolve().parents[1]


def test_two_ranks_keep_identical_parameters(tmp_path):
    env = dict(os.environ, OMP_NUM_THREADS='1',
               PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get('PYTHONPATH', '')]))
    cmd = [sys.executable, '-m', 'torch.distributed.run', '--standalone',
           '--nproc_per_node', '2', str(REPO / 'test' / 'ddp_worker.py'), str(tmp_path)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    rank0 = torch.load(tmp_path / 'rank0.pt', weights_only=True)
    rank1 = torch.load(tmp_path / 'rank1.pt', weights_only=True)
    assert rank0.keys() == rank1.keys() and len(rank0) > 0
    for name in rank0:
        assert torch.equal(rank0[name], rank1[name]), f'{name} differs between the ranks'
    # The replicas trained: they moved away from the seeded initial weights.
    torch.manual_seed(0)
    init = registry.build('h_te', tiny_train_config('x')['model_config']).state_dict()
    assert any(not torch.equal(init[k], rank0[k]) for k in rank0)
    assert (tmp_path / 'm.pt').is_file()  # rank 0 wrote the checkpoint
