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
The one discrete cosine transform of the package: orthonormal DCT-II over time.

`dct_matrix(n)` is the (n, n) matrix D with D[k, i] = w_k cos(pi (i + 1/2) k / n),
w_0 = sqrt(1 / n) and w_k = sqrt(2 / n) otherwise (the matrix of LTD and siMLPe's
`get_dct_matrix`).  It is orthonormal, so its inverse is its transpose.
"""

import math

import torch


def dct_matrix(n: int, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """Return the orthonormal DCT-II matrix (n, n): coefficients = D @ signal."""
    if not (n > 0):
        raise ValueError(f'DCT length must be positive, got {n}')
    # On the CPU even inside a `torch.device('meta')` block (checkpoint.load's shape
    # check): torch's meta cos is written in Python and imports torch._dynamo, sympy
    # and triton, 180 MB of resident memory the node then keeps.
    cpu = torch.device('cpu')
    k = torch.arange(n, dtype=torch.float64, device=cpu).unsqueeze(1)  # (n, 1) frequency
    i = torch.arange(n, dtype=torch.float64, device=cpu).unsqueeze(0)  # (1, n) time
    weight = torch.full((n, 1), math.sqrt(2.0 / n), dtype=torch.float64, device=cpu)
    weight[0] = math.sqrt(1.0 / n)
    return (weight * torch.cos(math.pi * (i + 0.5) * k / n)).to(dtype)


def dct(x: torch.Tensor, dim: int = 1) -> torch.Tensor:
    """Return the DCT-II coefficients of `x` along `dim` (same shape)."""
    d = dct_matrix(x.shape[dim], x.dtype).to(x.device)
    return torch.movedim(torch.tensordot(d, torch.movedim(x, dim, 0), dims=1), 0, dim)


def idct(c: torch.Tensor, dim: int = 1) -> torch.Tensor:
    """Invert dct(): return the signal whose coefficients along `dim` are `c`."""
    d = dct_matrix(c.shape[dim], c.dtype).to(c.device)
    return torch.movedim(torch.tensordot(d.T, torch.movedim(c, dim, 0), dims=1), 0, dim)
