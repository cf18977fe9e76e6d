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
95.45% for a Gaussian.  The calibration turns sigma into
sqrt((s_t * sigma) ** 2 + g_t ** 2), a per-frame scale s_t and per-axis
floor g_t fitted on the validation split so that there 68.27% of the
errors lie within 1 calibrated sigma and 95.45% within 2 ('scale_floor';
'scale': g_t = 0 and s_t the 68.27% quantile of |error| / sigma).  It is
stored in the checkpoint ('extra' -> uncertainty.CALIBRATION_KEY, per N:
s_t and the floor of the spread, sqrt(3) g_t) and reported on the test
split beside the raw coverage.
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
    method: str = 'scale_floor'          # 'scale_floor' (fits 1 and 2 sd) or 'scale' (1 sd)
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


def calibrated_sigma(sigma_m: np.ndarray, scale, floor_m=None) -> np.ndarray:
    """Return sqrt((scale_t * sigma) ** 2 + floor_t ** 2) of raw sigmas (N, T, ...)."""
    shape = (1, -1) + (1,) * (sigma_m.ndim - 2)
    out = sigma_m * np.asarray(scale, dtype=np.float64).reshape(shape)
    if floor_m is not None:
        out = np.sqrt(out ** 2 + np.asarray(floor_m, dtype=np.float64).reshape(shape) ** 2)
    return out


def fit_scale_and_floor(errors_m: np.ndarray, sigma_m: np.ndarray, floors: int = 24,
                        iterations: int = 30) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return per-frame scales (T,) and per-axis floors (T,) metres fitting 1 and 2 sd.

    Per frame: for each candidate floor (0 and quantiles of the errors) the
    scale that puts 68.27% of errors within 1 calibrated sigma (bisection),
    keeping the floor whose 2-sigma coverage is closest to 95.45%.
    """
    t_out = errors_m.shape[1]
    scales, floor_out = np.zeros(t_out), np.zeros(t_out)
    sig_all = np.broadcast_to(sigma_m, errors_m.shape)
    for t in range(t_out):
        e = errors_m[:, t].reshape(-1).astype(np.float64)
        sg = sig_all[:, t].reshape(-1).astype(np.float64)
        candidates = np.concatenate([[0.0], np.quantile(e, np.linspace(0.02, 0.6, floors))])
        best = (np.inf, 0.0, 0.0)
        for g in candidates:
            if np.mean(e <= g) > GAUSSIAN_1SD:
                break  # the floor alone covers more than 1 sd: larger ones even more
            lo, hi = 0.0, 1.0
            while np.mean(e <= np.sqrt((hi * sg) ** 2 + g ** 2)) < GAUSSIAN_1SD and hi < 1e6:
                hi *= 2.0
            for _ in range(iterations):
                mid = 0.5 * (lo + hi)
                inside = np.mean(e <= np.sqrt((mid * sg) ** 2 + g ** 2))
                lo, hi = (mid, hi) if inside < GAUSSIAN_1SD else (lo, mid)
            two = np.mean(e <= 2.0 * np.sqrt((hi * sg) ** 2 + g ** 2))
            if abs(two - GAUSSIAN_2SD) < best[0]:
                best = (abs(two - GAUSSIAN_2SD), hi, g)
        scales[t], floor_out[t] = best[1], best[2]
    return scales, floor_out


def coverage(errors_m: np.ndarray, sigma_m: np.ndarray, k: float) -> np.ndarray:
    """Return the fraction (T,) of errors (N, T, ...) within k sigmas (N, T, ...)."""
    inside = errors_m <= k * sigma_m
    return inside.reshape(inside.shape[0], inside.shape[1], -1).mean(axis=(0, 2))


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
    if config.method not in ('scale', 'scale_floor'):
        raise ValueError(f"method must be 'scale' or 'scale_floor', got {config.method!r}")
    scales, floors = {}, {}
    for n in config.num_samples:
        e_fit, s_fit = errors_and_sigmas(ckpt.model, fit_windows, fit_idx, n,
                                         config.batch_size, config.seed)
        if config.method == 'scale':
            scale, floor = fit_scale(e_fit / s_fit), np.zeros(e_fit.shape[1])
        else:
            scale, floor = fit_scale_and_floor(e_fit, s_fit)
        e_test, s_test = errors_and_sigmas(ckpt.model, test_windows, test_idx, n,
                                           config.batch_size, config.seed + 1)
        entry = {}
        for label, split_e, split_s in (('raw', e_test, s_test), ('calibrated', e_test, None),
                                        ('calibrated_fit', e_fit, None)):
            sig = split_s if label == 'raw' else calibrated_sigma(
                s_test if split_e is e_test else s_fit, scale, floor)
            entry[label] = {f'{k}sd': _at_horizons(coverage(split_e, sig, k), fps,
                                                   config.horizons_ms) for k in (1, 2)}
            entry[label]['mean_1sd'] = float(coverage(split_e, sig, 1).mean())
            entry[label]['mean_2sd'] = float(coverage(split_e, sig, 2).mean())
        entry['scale'] = _at_horizons(scale, fps, config.horizons_ms)
        entry['floor_mm'] = {h: 1000 * v for h, v in
                             _at_horizons(floor, fps, config.horizons_ms).items()}
        result['by_samples'][str(n)] = entry
        scales[str(n)] = [float(v) for v in scale]
        # Stored as a floor of the spread (Euclidean): sqrt(3) times the per-axis one.
        floors[str(n)] = [float(v * math.sqrt(3.0)) for v in floor]
    result['calibration'] = {'scale_per_frame': scales, 'floor_m_per_frame': floors,
                             'method': config.method, 'fitted_on': config.fit_split,
                             'target_1sd': GAUSSIAN_1SD, 'target_2sd': GAUSSIAN_2SD,
                             'fit_windows': int(len(fit_idx))}
    if output:
        result['written'] = str(write_calibration(ckpt.path, output, result['calibration']))
    return result


def format_table(result: Dict[str, Any]) -> str:
    """Return coverage (%) within 1 and 2 sigma per horizon, raw and calibrated."""
    horizons = list(result['config']['horizons_ms'])
    lines = [f"coverage (%) of true coordinates, {result['test_windows']} "
             f"{result['config']['test_split']} windows (Gaussian: 68.3 / 95.4); "
             'horizon (ms):',
             f"{'N':>3s} {'sigma':<12s}{'within':>7s}" + ''.join(f'{h:>7}' for h in horizons)]
    for n, entry in result['by_samples'].items():
        for label in ('raw', 'calibrated'):
            for k in (1, 2):
                row = entry[label][f'{k}sd']
                lines.append(f'{n:>3s} {label:<12s}{k:>5d} sd'
                             + ''.join(f'{100 * row[h]:7.1f}' for h in horizons))
        lines.append(f"{n:>3s} {'scale':<12s}{'':>7s}"
                     + ''.join(f"{entry['scale'][h]:7.3g}" for h in horizons))
        lines.append(f"{n:>3s} {'floor (mm)':<12s}{'':>7s}"
                     + ''.join(f"{entry['floor_mm'][h]:7.1f}" for h in horizons))
        lines.append(f"{n:>3s} mean over frames: raw {100 * entry['raw']['mean_1sd']:.1f} / "
                     f"{100 * entry['raw']['mean_2sd']:.1f}, calibrated "
                     f"{100 * entry['calibrated']['mean_1sd']:.1f} / "
                     f"{100 * entry['calibrated']['mean_2sd']:.1f}, on the fit split "
                     f"{100 * entry['calibrated_fit']['mean_1sd']:.1f} / "
                     f"{100 * entry['calibrated_fit']['mean_2sd']:.1f}")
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
