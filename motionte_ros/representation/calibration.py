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
Is the Monte-Carlo dropout uncertainty calibrated?  `motionte represent calibrate`.

The forecast is the deterministic prediction and its uncertainty the
per-axis standard deviation sigma = spread / sqrt(3) of N dropout passes
(models/uncertainty.py; what predictor.py publishes in MotionForecast).
Per horizon, the coverage is the fraction of true coordinates of the
scored joints within 1 and 2 sigma of the forecast, against 68.27% and
95.45% for a Gaussian.  The calibration is a per-frame scale s_t fitted on
the validation split so that 68.27% of |error| / sigma lie below s_t (the
published sigma is s_t times the raw one), and, because the errors have
heavier tails than a Gaussian, per coverage level p of `levels` the
per-frame multiple k_p,t of the calibrated sigma below which p of the
validation errors lie: the stated p-interval is forecast +- k_p,t sigma.
Both are stored in the checkpoint ('extra' -> uncertainty.CALIBRATION_KEY,
per N) and the coverage of every stated interval is reported on the test
split, beside the raw spread's coverage of +-1 and 2 sigma.
"""

import argparse
from dataclasses import dataclass, field
import math
from pathlib import Path
import sys
from typing import Any, Dict, Sequence, Tuple

from motionte_ros import checkpoint, cpu, evaluate, metrics
from motionte_ros.config import load_yaml, to_dict, write_json
from motionte_ros.models.uncertainty import CALIBRATION_KEY, mc_dropout_predict
import numpy as np
import torch

GAUSSIAN_1SD = math.erf(1 / math.sqrt(2))  # 0.6827
GAUSSIAN_2SD = math.erf(2 / math.sqrt(2))  # 0.9545


@dataclass(frozen=True)
class CalibrateConfig:
    """Splits, windows and pass counts of the calibration check."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    fit_split: str = 'val'               # split the per-frame scale is fitted on
    levels: Tuple[float, ...] = (0.5, GAUSSIAN_1SD, 0.9, GAUSSIAN_2SD)  # stated intervals
    test_split: str = 'test'             # split the coverage is reported on
    num_samples: Tuple[int, ...] = (8, 32)  # Monte-Carlo passes N, each calibrated
    horizons_ms: Tuple[int, ...] = metrics.HORIZONS_MS  # horizons reported, milliseconds
    windows_per_action: int = 200        # seeded windows per action of each split
    seed: int = 0                        # seeds the windows and the dropout masks
    batch_size: int = 50                 # windows per batch (times N in one forward)
    num_threads: int = 2                 # CPU threads


def normalised_errors(model, windows, indices: np.ndarray, num_samples: int,
                      batch_size: int = 50, seed: int = 0) -> np.ndarray:
    """Return |truth - forecast| / sigma (N, T_out, J-1, 3) for the scored joints."""
    errors_m, sigma_m = errors_and_sigmas(model, windows, indices, num_samples, batch_size,
                                          seed)
    return errors_m / sigma_m


@torch.no_grad()
def errors_and_sigmas(model, windows, indices: np.ndarray, num_samples: int,
                      batch_size: int = 50, seed: int = 0) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return |truth - forecast| (N, T_out, J-1, 3) and raw sigma (N, T_out, J-1, 1), metres.

    For the scored joints.  The forecast is the deterministic prediction,
    sigma the per-axis std spread / sqrt(3) of `num_samples` dropout passes;
    the model sees the last of the windows' frames if it observes fewer.
    """
    torch.manual_seed(seed)
    model.eval()
    joints = list(metrics.SCORED_JOINTS)
    errors, sigmas = [], []
    for i in range(0, len(indices), batch_size):
        x, y = windows.gather(indices[i:i + batch_size])
        x = torch.from_numpy(np.ascontiguousarray(x[:, -model.input_frames:]))
        y = torch.from_numpy(np.ascontiguousarray(y))
        forecast = model(x)
        _, spread_m = mc_dropout_predict(model, x, num_samples)  # (B, T, J)
        sigma_m = (spread_m / math.sqrt(3.0)).clamp_min(1e-9).unsqueeze(-1)  # (B, T, J, 1)
        errors.append((y - forecast).abs()[:, :, joints].numpy().astype(np.float32))
        sigmas.append(sigma_m[:, :, joints].numpy().astype(np.float32))
    return np.concatenate(errors), np.concatenate(sigmas)


def coverage_per_frame(z: np.ndarray, k: float, scale_per_frame=None) -> np.ndarray:
    """Return the fraction (T,) of normalised errors (N, T, ...) within k (scaled) sigma."""
    scale = np.ones(z.shape[1]) if scale_per_frame is None else np.asarray(scale_per_frame)
    assert scale.shape == (z.shape[1],), f'expected {z.shape[1]} scales, got {scale.shape}'
    inside = z <= k * scale.reshape((1, -1) + (1,) * (z.ndim - 2))
    return inside.reshape(z.shape[0], z.shape[1], -1).mean(axis=(0, 2))


def fit_multipliers(z: np.ndarray, levels: Sequence[float]) -> Dict[float, np.ndarray]:
    """Return {p: k (T,)}: the p quantile per frame of calibrated |error| / sigma (N, T, ...)."""
    flat = np.moveaxis(z, 1, 0).reshape(z.shape[1], -1)  # (T, N * ...)
    return {float(p): np.quantile(flat, p, axis=1) for p in levels}


def fit_scale(z: np.ndarray, target: float = GAUSSIAN_1SD) -> np.ndarray:
    """Return per-frame scales (T,): the `target` quantile of normalised errors (N, T, ...)."""
    flat = np.moveaxis(z, 1, 0).reshape(z.shape[1], -1)  # (T, N * ...)
    return np.quantile(flat, target, axis=1)


def write_calibration(source, destination, calibration: Dict[str, Any]) -> Path:
    """Copy checkpoint `source` to `destination` with the calibration in its 'extra' dict."""
    blob = checkpoint.read_raw(source)
    blob['extra'] = {**(blob.get('extra') or {}), CALIBRATION_KEY: calibration}
    return checkpoint.write_raw(blob, destination)


def _at_horizons(per_frame: np.ndarray, fps: float, horizons_ms: Sequence[int]) -> Dict:
    return {int(ms): float(per_frame[metrics.horizon_frame(ms, fps) - 1]) for ms in horizons_ms}


def run(checkpoint_path, config: CalibrateConfig = CalibrateConfig(), fit_windows=None,
        test_windows=None, fps=None, output=None) -> Dict[str, Any]:
    """Fit the per-frame scales on one split, report raw and calibrated coverage on another."""
    cpu.use_cpu(config.num_threads)
    ckpt = checkpoint.load(checkpoint_path)
    if fit_windows is None or test_windows is None:
        base = evaluate.EvalConfig(data=dict(config.data))
        fit_windows, fps, _ = evaluate.load_test_windows(
            evaluate.EvalConfig(data=base.data, split=config.fit_split))
        test_windows, _, _ = evaluate.load_test_windows(
            evaluate.EvalConfig(data=base.data, split=config.test_split))
    assert fps is not None, 'pass the fps of the windows'
    fit_idx = evaluate.select_windows(fit_windows.labels, config.windows_per_action,
                                      config.seed)
    test_idx = evaluate.select_windows(test_windows.labels, config.windows_per_action,
                                       config.seed)
    assert len(fit_idx) and len(test_idx), 'no windows to fit or test on'
    result = {'config': to_dict(config), 'fps': fps, 'checkpoint': str(ckpt.path),
              'fit_windows': int(len(fit_idx)), 'test_windows': int(len(test_idx)),
              'gaussian': {'1sd': GAUSSIAN_1SD, '2sd': GAUSSIAN_2SD}, 'by_samples': {}}
    scales, multipliers = {}, {}
    result['levels'] = [float(p) for p in config.levels]
    for n in config.num_samples:
        z_fit = normalised_errors(ckpt.model, fit_windows, fit_idx, n, config.batch_size,
                                  config.seed)
        scale = fit_scale(z_fit)
        k = fit_multipliers(z_fit / scale.reshape(1, -1, 1, 1), config.levels)
        z_test = normalised_errors(ckpt.model, test_windows, test_idx, n, config.batch_size,
                                   config.seed + 1)
        entry = {'raw': {}, 'stated': {}}
        for sd in (1, 2):
            per_frame = coverage_per_frame(z_test, sd)
            entry['raw'][f'{sd}sd'] = _at_horizons(per_frame, fps, config.horizons_ms)
            entry['raw'][f'mean_{sd}sd'] = float(per_frame.mean())
        for p, k_p in k.items():
            test_cov = coverage_per_frame(z_test, 1.0, scale * k_p)
            at = _at_horizons(test_cov, fps, config.horizons_ms)
            entry['stated'][f'{p:.4f}'] = {
                'level': p, 'coverage': at, 'mean': float(test_cov.mean()),
                'fit_mean': float(coverage_per_frame(z_fit, 1.0, scale * k_p).mean()),
                'multiplier': _at_horizons(k_p, fps, config.horizons_ms),
                'max_deviation': float(max(abs(v - p) for v in at.values()))}
        entry['scale'] = _at_horizons(scale, fps, config.horizons_ms)
        result['by_samples'][str(n)] = entry
        scales[str(n)] = [float(v) for v in scale]
        multipliers[str(n)] = {f'{p:.4f}': [float(v) for v in k_p] for p, k_p in k.items()}
    result['calibration'] = {'scale_per_frame': scales, 'interval_multipliers': multipliers,
                             'fitted_on': config.fit_split, 'target_1sd': GAUSSIAN_1SD,
                             'fit_windows': int(len(fit_idx))}
    if output:
        result['written'] = str(write_calibration(ckpt.path, output, result['calibration']))
    return result


def format_table(result: Dict[str, Any]) -> str:
    """Return coverage (%) per horizon: raw +-1 and 2 sigma, and every stated interval."""
    horizons = list(result['config']['horizons_ms'])
    lines = [f"coverage (%) of true coordinates, {result['test_windows']} "
             f"{result['config']['test_split']} windows; horizon (ms):",
             f"{'N':>3s} {'interval':<20s}" + ''.join(f'{h:>7}' for h in horizons)
             + '   mean  (fit)']
    for n, entry in result['by_samples'].items():
        for sd in (1, 2):
            row = entry['raw'][f'{sd}sd']
            lines.append(f"{n:>3s} {f'raw +-{sd} sd':<20s}"
                         + ''.join(f'{100 * row[h]:7.1f}' for h in horizons)
                         + f"{100 * entry['raw'][f'mean_{sd}sd']:7.1f}")
        for stated in entry['stated'].values():
            row = stated['coverage']
            label = f"stated {100 * stated['level']:.1f}%"
            lines.append(f'{n:>3s} {label:<20s}'
                         + ''.join(f'{100 * row[h]:7.1f}' for h in horizons)
                         + f"{100 * stated['mean']:7.1f} ({100 * stated['fit_mean']:.1f})")
        lines.append(f"{n:>3s} {'scale s_t':<20s}"
                     + ''.join(f"{entry['scale'][h]:7.3g}" for h in horizons))
        for stated in entry['stated'].values():
            label = f"k for {100 * stated['level']:.1f}%"
            lines.append(f'{n:>3s} {label:<20s}'
                         + ''.join(f"{stated['multiplier'][h]:7.3g}" for h in horizons))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte represent calibrate --checkpoint C.pt [--output C2.pt] [--json PATH]`."""
    parser = argparse.ArgumentParser(prog='motionte represent calibrate',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', required=True, help='temporal encoder checkpoint')
    parser.add_argument('--config', help='YAML with a calibrate: section '
                        '(config/represent.yaml)')
    parser.add_argument('--output', help='write the checkpoint with the fitted scales here '
                        '(may be the input path)')
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    config = (load_yaml(CalibrateConfig, args.config, section='calibrate') if args.config
              else CalibrateConfig())
    result = run(args.checkpoint, config, output=args.output)
    print(format_table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
