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
Memory of a process from /proc (Linux): resident, peak resident and proportional, in MB.

Imports nothing heavy, so a benchmark can watch a node without loading torch
itself (a second torch process would share, and hide, the node's pages).
"""

from typing import Dict, Union

_STATUS_KEYS = {'VmRSS': 'rss_mb', 'VmHWM': 'peak_rss_mb'}


def process_memory_mb(pid: Union[int, str] = 'self', pss: bool = False) -> Dict[str, float]:
    """
    Return rss_mb (VmRSS), peak_rss_mb (VmHWM) and pss_mb of process `pid`.

    PSS splits pages shared with other processes among them; the kernel walks
    every page to count it (2.4 ms for a 500 MB node against 15 us for RSS),
    so it is read only with `pss` and is NaN otherwise, as is any figure that
    cannot be read (no /proc, process gone).
    """
    values = {name: float('nan') for name in ('rss_mb', 'peak_rss_mb', 'pss_mb')}
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                key, _, rest = line.partition(':')
                if key in _STATUS_KEYS:
                    values[_STATUS_KEYS[key]] = int(rest.split()[0]) / 1024.0
        if pss:
            with open(f'/proc/{pid}/smaps_rollup') as f:
                for line in f:
                    if line.startswith('Pss:'):
                        values['pss_mb'] = int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return values
