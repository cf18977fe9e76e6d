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
CPU set-up for torch work: thread count and flush-to-zero of denormal floats.

Saturated sigmoid units (the paper's H-TE with its sparse Gaussian
initialisation) produce gradients below 1e-38; denormal arithmetic on them
made an H-TE training step 2.5 times slower (3,200 against 8,300 windows/s
on 2 threads; docs/models.md, "Speed").  Flushing them to zero changes no result
above 1e-38.  The flag is a per-thread CPU state that threads inherit when
they are created, so `use_cpu` must run before the first parallel torch op
starts torch's thread pool (the start of every command and node does it).
"""

from motionte_ros.memory import process_memory_mb
import torch


def use_cpu(num_threads: int) -> None:
    """Flush denormals to zero, then use `num_threads` torch CPU threads."""
    assert num_threads > 0, f'num_threads must be positive, got {num_threads}'
    torch.set_flush_denormal(True)
    torch.set_num_threads(num_threads)


# Shared libraries that only GPU work executes (the PyPI torch build ships them).
_GPU_LIBRARY_MARKERS = ('/nvidia/', 'libtorch_cuda', 'libc10_cuda', 'libnccl', 'libcusparseLt',
                        'libnvshmem', 'libcudnn', 'libcublas', 'libnvrtc', 'libnvJitLink')
_MADV_PAGEOUT = 21  # Linux >= 5.4: reclaim these pages now


def release_gpu_library_pages() -> float:
    """
    Drop the resident pages of GPU-only libraries from a CPU-only process; return MB freed.

    torch from PyPI is the CUDA build: importing it maps about 300 MB of
    CUDA libraries (cuBLASLt, NVRTC, nvJitLink, libtorch_cuda, ...) whose
    pages the loader touches once and a CPU process never runs.  They are
    clean, read-only file pages, so asking the kernel to page them out
    (madvise MADV_PAGEOUT) loses nothing: were one needed again, it would be
    read back from the file.  On a CPU build of torch there is nothing to
    drop and this returns about 0.  Linux only; elsewhere it does nothing.
    """
    import ctypes
    import ctypes.util
    try:
        libc = ctypes.CDLL(ctypes.util.find_library('c') or None, use_errno=True)
        with open('/proc/self/maps') as f:
            maps = f.read().splitlines()
    except OSError:
        return 0.0
    libc.madvise.argtypes = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int)
    before = process_memory_mb()['rss_mb']
    for line in maps:
        fields = line.split()
        if len(fields) < 6 or 'w' in fields[1]:
            continue  # anonymous, or writable (data that may be live)
        if any(marker in fields[5] for marker in _GPU_LIBRARY_MARKERS):
            start, end = (int(a, 16) for a in fields[0].split('-'))
            libc.madvise(start, end - start, _MADV_PAGEOUT)  # failure: pages just stay
    return max(0.0, before - process_memory_mb()['rss_mb'])
