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

"""CPU set-up and process memory: denormals, threads, GPU library pages, /proc figures."""

import math

from motionte_ros import cpu
from motionte_ros.memory import process_memory_mb
import pytest
import torch


def test_use_cpu_flushes_denormals_and_sets_the_threads():
    cpu.use_cpu(1)
    assert torch.get_num_threads() == 1
    tiny = torch.tensor([1e-39], dtype=torch.float32)  # a float32 denormal
    assert float(tiny * 1.0) == 0.0
    assert float(torch.tensor([1e-30]) * 1.0) > 0.0  # normal numbers are untouched


def test_process_memory_reads_this_process():
    memory = process_memory_mb(pss=True)
    if math.isnan(memory['rss_mb']):
        pytest.skip('no /proc here')
    assert 10.0 < memory['rss_mb'] <= memory['peak_rss_mb']
    assert 0.0 < memory['pss_mb'] <= memory['rss_mb'] + 1.0
    assert math.isnan(process_memory_mb()['pss_mb'])  # only read when asked
    assert math.isnan(process_memory_mb(2 ** 30)['rss_mb'])  # no such process


def test_releasing_gpu_library_pages_keeps_torch_working():
    freed_mb = cpu.release_gpu_library_pages()
    assert freed_mb >= 0.0
    layer = torch.nn.Linear(30, 20)
    x = torch.randn(4, 30)
    torch.testing.assert_close(layer(x), x @ layer.weight.T + layer.bias)
