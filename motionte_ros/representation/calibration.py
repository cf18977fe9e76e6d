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

The forecast is the deterministic prediction, the raw uncertainty the
per-axis standard deviation spread / sqrt(3) of N dropout passes
(models/uncertainty.py).  The published sigma is that times a per-frame
scale s_t and, with spread_model 'roughness', times (r / r_ref) ** gamma
of the observed window's roughness r (uncertainty.input_roughness_per_s):
gamma is the least-squares slope of the log window-median |error| / raw
sigma on log r, s_t the per-frame 68.27% quantile of |error| / (raw sigma
x roughness factor), and, because the errors have heavier tails than a
Gaussian, per coverage level p of `levels` the per-frame multiple k_p,t of
sigma below which p of the errors lie: the stated p-interval is forecast +-
k_p,t sigma.  With multipliers 'pooled' the quantiles are those of the fit
windows' errors under the fit on all of them; with 'out_of_group' those of
each (source, action) group's errors under the fit on the other groups,
i.e. what the intervals meet on motion they were not fitted on (a
cross-conformal estimate), with 'out_of_group_equal' each group weighing
the same.  All are fitted on the pooled `fit_sources` (never the test
split) and stored in the checkpoint ('extra' -> uncertainty.CALIBRATION_KEY,
per N); the coverage of every stated interval is reported on the test
split beside the raw spread's coverage of +-1 and 2 sigma, and, for every
recipe (spread model x multipliers), the coverage on each (source, action)
group of the fit on the others and, with two or more fit sources, the
transfer from one source to another: the selection protocol.
"""

import argparse
from dataclasses import dataclass, field
import math
from pathlib import Path
import sys
from typing import Any, Dict, Mapping, Sequence, Tuple

from motionte_ros import cpu, metrics
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.models import checkpoint
from motionte_ros.models import uncertainty
from motionte_ros.models.uncertainty import CALIBRATION_KEY, mc_dropout_predict
from motionte_ros.online.interval_adaptation import GAUSSIAN_1SD  # 0.6827
from motionte_ros.training import evaluate
import numpy as np
import torch

GAUSSIAN_2SD = math.erf(2 / math.sqrt(2))  # 0.9545
# 'per_frame': sigma = s_t * raw sigma; 'roughness': also times (r / r_ref) ** gamma.
SPREAD_MODELS = ('per_frame', 'roughness')
# k_p,t: quantiles of the fit windows' errors under the fit on all ('pooled'), or of
# each group's errors under the fit on the other groups ('out_of_group'; '_equal':
# each group weighs the same, not each window).
MULTIPLIER_OPTIONS = ('pooled', 'out_of_group', 'out_of_group_equal')
# The exp-map benchmark files as a fit source (expmap_windows).
EXPMAP_SOURCE = 'expmap'


@dataclass(frozen=True)
class CalibrateConfig:
    """Fit sources, spread model, windows and pass counts of the calibration."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    # Pooled for the fit: dataset splits and/or 'expmap' (expmap_windows); never test_split.
    fit_sources: Tuple[str, ...] = ('val', EXPMAP_SOURCE)
    spread_model: str = 'roughness'      # one of SPREAD_MODELS
    multipliers: str = 'out_of_group'    # one of MULTIPLIER_OPTIONS
    levels: Tuple[float, ...] = (0.5, GAUSSIAN_1SD, 0.9, GAUSSIAN_2SD)  # stated intervals
    test_split: str = 'test'             # split the coverage is reported on
    num_samples: Tuple[int, ...] = (8, 32)  # Monte-Carlo passes N, each calibrated
    horizons_ms: Tuple[int, ...] = metrics.HORIZONS_MS  # horizons reported, milliseconds
    windows_per_action: int = 200        # seeded windows per action of each source and split
    seed: int = 0                        # seeds the windows and the dropout masks
    batch_size: int = 50                 # windows per batch (times N in one forward)
    num_threads: int = 2                 # CPU threads

    def __post_init__(self):
        """Reject an unknown spread model or multiplier option and a fit on the test split."""
        if self.spread_model not in SPREAD_MODELS:
            raise ValueError(f'spread_model must be one of {SPREAD_MODELS}, got '
                             f'{self.spread_model!r}')
        if self.multipliers not in MULTIPLIER_OPTIONS:
            raise ValueError(f'multipliers must be one of {MULTIPLIER_OPTIONS}, got '
                             f'{self.multipliers!r}')
        if not self.fit_sources or self.test_split in self.fit_sources:
            raise ValueError(f'fit_sources {list(self.fit_sources)} must be non-empty and '
                             f'leave out the test split {self.test_split!r}')


def expmap_windows(data: Mapping[str, Any]):
    """
    Return the window pairs (WindowSet) of the exp-map benchmark files usable for a fit.

    Both benchmark splits (the encoders train on AMC/BVH trials only), less
    any file that is a copy of a CMU trial of the dataset in any split
    (copies.is_copy) and any file of an action that a test-split recording
    also shows: the benchmark names no subjects, so such a file could be a
    test subject's trial.  Windows as the dataset cuts them (its rate,
    lengths and stride); labels are class indices.
    """
    from motionte_ros.data.copies import is_copy
    from motionte_ros.data.dataset import build_dataset, DataConfig, resolve_data_root
    from motionte_ros.data.windows import make_window_set
    from motionte_ros.representation import corpus
    config = from_dict(DataConfig, {**dict(data), 'short_trials': 'keep'}, where='data')
    ds = build_dataset(config)
    cmu = [corpus._from_dataset(r) for r in ds.recordings]
    test_actions = {r.action for r in ds.recordings if r.split == 'test'}
    folder = resolve_data_root(config) / corpus.EXPMAP_FOLDER
    kept = [rec for rec in corpus.read_expmap_recordings(folder, config.fps)
            if rec.action not in test_actions and not any(is_copy(rec, c) for c in cmu)]
    if not kept:
        raise ValueError(f'no exp-map file in {folder} is usable for a fit')
    lengths = np.array([r.num_frames for r in kept], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    return make_window_set(np.concatenate([r.positions_m for r in kept]), offsets, lengths,
                           [r.label for r in kept], range(len(kept)), config.input_frames,
                           config.output_frames, config.stride_frames)


@torch.no_grad()
def errors_and_sigmas(model, windows, indices: np.ndarray, num_samples: int,
                      batch_size: int = 50, seed: int = 0, fps: float = 60.0
                      ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return |truth - forecast| (N, T_out, J-1, 3), raw sigma (N, T_out, J-1, 1) and roughness (N,).

    Metres, for the scored joints; roughness in 1/s of the observed frames
    (uncertainty.input_roughness_per_s).  The forecast is the deterministic
    prediction, sigma the per-axis std spread / sqrt(3) of `num_samples`
    dropout passes; the model sees the last of the windows' frames if it
    observes fewer.
    """
    torch.manual_seed(seed)
    model.eval()
    joints = list(metrics.SCORED_JOINTS)
    errors, sigmas, rough = [], [], []
    for i in range(0, len(indices), batch_size):
        x, y = windows.gather(indices[i:i + batch_size])
        x = torch.from_numpy(np.ascontiguousarray(x[:, -model.input_frames:]))
        y = torch.from_numpy(np.ascontiguousarray(y))
        forecast = model(x)
        _, spread_m = mc_dropout_predict(model, x, num_samples)  # (B, T, J)
        sigma_m = (spread_m / math.sqrt(3.0)).clamp_min(1e-9).unsqueeze(-1)  # (B, T, J, 1)
        errors.append((y - forecast).abs()[:, :, joints].numpy().astype(np.float32))
        sigmas.append(sigma_m[:, :, joints].numpy().astype(np.float32))
        rough.append(uncertainty.input_roughness_per_s(x, fps).numpy().astype(np.float64))
    return np.concatenate(errors), np.concatenate(sigmas), np.concatenate(rough)


def coverage_per_frame(z: np.ndarray, k: float, scale_per_frame=None) -> np.ndarray:
    """Return the fraction (T,) of normalised errors (N, T, ...) within k (scaled) sigma."""
    scale = np.ones(z.shape[1]) if scale_per_frame is None else np.asarray(scale_per_frame)
    assert scale.shape == (z.shape[1],), f'expected {z.shape[1]} scales, got {scale.shape}'
    inside = z <= k * scale.reshape((1, -1) + (1,) * (z.ndim - 2))
    return inside.reshape(z.shape[0], z.shape[1], -1).mean(axis=(0, 2))


def fit_multipliers(z: np.ndarray, levels: Sequence[float], window_weights=None
                    ) -> Dict[float, np.ndarray]:
    """
    Return {p: k (T,)}: the p quantile per frame of calibrated |error| / sigma (N, T, ...).

    window_weights (N,): each window's weight (its coordinates share it);
    None: all alike.
    """
    flat = np.moveaxis(z, 1, 0).reshape(z.shape[1], -1)  # (T, N * ...)
    if window_weights is None:
        return {float(p): np.quantile(flat, p, axis=1) for p in levels}
    weights = np.repeat(np.asarray(window_weights, np.float64), flat.shape[1] // z.shape[0])
    return {float(p): np.quantile(flat, p, axis=1, weights=weights, method='inverted_cdf')
            for p in levels}


def fit_scale(z: np.ndarray, target: float = GAUSSIAN_1SD) -> np.ndarray:
    """Return per-frame scales (T,): the `target` quantile of normalised errors (N, T, ...)."""
    flat = np.moveaxis(z, 1, 0).reshape(z.shape[1], -1)  # (T, N * ...)
    return np.quantile(flat, target, axis=1)


def fit_roughness_exponent(z: np.ndarray, roughness_per_s: np.ndarray) -> Tuple[float, float]:
    """
    Return (gamma, r_ref): the slope of log window-median z (N, T, ...) on log roughness (N,).

    r_ref is the median roughness, where the factor (r / r_ref) ** gamma is 1.
    """
    assert z.shape[0] == roughness_per_s.shape[0] >= 2, 'need a roughness per window, >= 2'
    log_z = np.log(np.maximum(np.median(z.reshape(z.shape[0], -1), axis=1), 1e-9))
    log_r = np.log(roughness_per_s)
    gamma = float(np.polyfit(log_r, log_z, 1)[0]) if np.ptp(log_r) > 0 else 0.0
    return gamma, float(np.median(roughness_per_s))


def fit_sigma(errors_m, sigmas_m, roughness_per_s, spread_model: str) -> Dict[str, Any]:
    """Return {'scale' (T,), 'exponent', 'reference_per_s'}: sigma's fit, no multipliers."""
    z = errors_m / sigmas_m
    gamma, reference = (fit_roughness_exponent(z, roughness_per_s)
                        if spread_model == 'roughness' else (0.0, 1.0))
    return {'scale': fit_scale(z / _factor(roughness_per_s, gamma, reference)),
            'exponent': gamma, 'reference_per_s': reference}


def calibrated_errors(errors_m, sigmas_m, roughness_per_s, fitted: Mapping[str, Any]
                      ) -> np.ndarray:
    """Return |error| / sigma (N, T, J, 1 or 3): in units of the sigma `fitted` publishes."""
    sigma = (sigmas_m * _factor(roughness_per_s, fitted['exponent'], fitted['reference_per_s'])
             * np.asarray(fitted['scale']).reshape(1, -1, 1, 1))
    return errors_m / sigma


def out_of_group_errors(errors_m, sigmas_m, roughness_per_s, spread_model: str,
                        groups: np.ndarray) -> np.ndarray:
    """
    Return |error| / sigma (N, T, J, ...), each group's sigma fitted on the other groups.

    groups (N,): a label per window; needs two or more groups.
    """
    groups = np.asarray(groups)
    names = sorted(set(groups.tolist()))
    if len(names) < 2:
        raise ValueError(f'out-of-group multipliers need two or more groups, got {names}')
    out = np.empty(errors_m.shape, np.float64)
    for name in names:
        held = groups == name
        fitted = fit_sigma(errors_m[~held], sigmas_m[~held], roughness_per_s[~held],
                           spread_model)
        out[held] = calibrated_errors(errors_m[held], sigmas_m[held], roughness_per_s[held],
                                      fitted)
    return out


def fit_spread(errors_m, sigmas_m, roughness_per_s, spread_model: str,
               levels: Sequence[float], multipliers: str = 'pooled',
               groups=None) -> Dict[str, Any]:
    """
    Return {'scale' (T,), 'exponent', 'reference_per_s', 'multipliers' {p: (T,)}}.

    multipliers (MULTIPLIER_OPTIONS) 'pooled': k_p,t the p quantile of the
    windows' |error| / sigma under this fit; 'out_of_group': of each group's
    under the fit on the other groups (groups (N,) labels the windows),
    '_equal' with each group weighing the same.  The out-of-group 68.27%
    quantile is folded into the scale, so k = 1 for 68.27% with either.
    """
    fitted = fit_sigma(errors_m, sigmas_m, roughness_per_s, spread_model)
    if multipliers == 'pooled':
        fitted['multipliers'] = fit_multipliers(
            calibrated_errors(errors_m, sigmas_m, roughness_per_s, fitted), levels)
        return fitted
    assert multipliers in MULTIPLIER_OPTIONS, f'unknown multipliers {multipliers!r}'
    assert groups is not None and len(groups) == len(errors_m), 'need a group per window'
    z = out_of_group_errors(errors_m, sigmas_m, roughness_per_s, spread_model, groups)
    weights = None
    if multipliers == 'out_of_group_equal':
        _, inverse, counts = np.unique(np.asarray(groups), return_inverse=True,
                                       return_counts=True)
        weights = 1.0 / counts[inverse]
    one_sd = fit_multipliers(z, (GAUSSIAN_1SD,), weights)[GAUSSIAN_1SD]
    fitted['scale'] = fitted['scale'] * one_sd
    fitted['multipliers'] = {p: k / one_sd
                             for p, k in fit_multipliers(z, levels, weights).items()}
    return fitted


def _factor(roughness_per_s, gamma: float, reference: float) -> np.ndarray:
    return uncertainty.roughness_factor(roughness_per_s, gamma, reference).reshape(-1, 1, 1, 1)


def stated_coverage(errors_m, sigmas_m, roughness_per_s, fitted: Mapping[str, Any]
                    ) -> Dict[float, np.ndarray]:
    """Return {p: share (T,) of true coordinates within forecast +- k_p,t * sigma}."""
    z = errors_m / (sigmas_m * _factor(roughness_per_s, fitted['exponent'],
                                       fitted['reference_per_s']))
    return {p: coverage_per_frame(z, 1.0, fitted['scale'] * k_p)
            for p, k_p in fitted['multipliers'].items()}


def write_calibration(source, destination, calibration: Dict[str, Any]) -> Path:
    """Copy checkpoint `source` to `destination` with the calibration in its 'extra' dict."""
    blob = checkpoint.read_raw(source)
    blob['extra'] = {**(blob.get('extra') or {}), CALIBRATION_KEY: calibration}
    return checkpoint.write_raw(blob, destination)


def _at_horizons(per_frame: np.ndarray, fps: float, horizons_ms: Sequence[int]) -> Dict:
    return {int(ms): float(per_frame[metrics.horizon_frame(ms, fps) - 1]) for ms in horizons_ms}


def _load_fit_windows(config: CalibrateConfig) -> Dict[str, Any]:
    windows = {}
    for source in config.fit_sources:
        if source == EXPMAP_SOURCE:
            windows[source] = expmap_windows(config.data)
        else:
            windows[source], _, _ = evaluate.load_test_windows(
                evaluate.EvalConfig(data=dict(config.data), split=source))
    return windows


def _coverage_entry(cover: Dict[float, np.ndarray], fps, horizons_ms) -> Dict[str, Any]:
    out = {}
    for p, per_frame in cover.items():
        at = _at_horizons(per_frame, fps, horizons_ms)
        out[f'{p:.4f}'] = {'level': p, 'coverage': at, 'mean': float(per_frame.mean()),
                           'max_deviation': float(max(abs(v - p) for v in at.values()))}
    return out


def run(checkpoint_path, config: CalibrateConfig = CalibrateConfig(), fit_windows=None,
        test_windows=None, fps=None, output=None) -> Dict[str, Any]:
    """
    Fit the spread calibration on the fit sources, report coverage on the test split.

    fit_windows: {source: WindowSet} (or one WindowSet) instead of loading
    config.fit_sources; test_windows and fps with it.
    """
    cpu.use_cpu(config.num_threads)
    ckpt = checkpoint.load(checkpoint_path)
    if fit_windows is None or test_windows is None:
        from motionte_ros.data.dataset import DataConfig
        fps = float(from_dict(DataConfig, dict(config.data), where='data').fps)
        fit_windows = _load_fit_windows(config)
        test_windows, _, _ = evaluate.load_test_windows(
            evaluate.EvalConfig(data=dict(config.data), split=config.test_split))
    if not isinstance(fit_windows, Mapping):
        fit_windows = {'fit': fit_windows}
    assert fps is not None, 'pass the fps of the windows'
    fit_idx = {name: evaluate.select_windows(w.labels, config.windows_per_action, config.seed)
               for name, w in fit_windows.items()}
    test_idx = evaluate.select_windows(test_windows.labels, config.windows_per_action,
                                       config.seed)
    assert all(len(i) for i in fit_idx.values()) and len(test_idx), \
        'no windows to fit or test on'
    result = {'config': to_dict(config), 'fps': fps, 'checkpoint': str(ckpt.path),
              'fit_windows': {name: int(len(i)) for name, i in fit_idx.items()},
              'test_windows': int(len(test_idx)),
              'gaussian': {'1sd': GAUSSIAN_1SD, '2sd': GAUSSIAN_2SD}, 'by_samples': {},
              'transfer': {}, 'levels': [float(p) for p in config.levels]}
    stored = {'scale_per_frame': {}, 'interval_multipliers': {}}
    rough = {'exponent': {}, 'reference_per_s': {}}
    labels = {name: fit_windows[name].labels[idx] for name, idx in fit_idx.items()}
    groups = np.concatenate([[f'{name}/{label}' for label in labels[name]] for name in labels])
    for n in config.num_samples:
        parts = {name: errors_and_sigmas(ckpt.model, fit_windows[name], idx, n,
                                         config.batch_size, config.seed, fps)
                 for name, idx in fit_idx.items()}
        pooled = [np.concatenate([part[i] for part in parts.values()]) for i in range(3)]
        fitted = fit_spread(*pooled, config.spread_model, config.levels, config.multipliers,
                            groups)
        test = errors_and_sigmas(ckpt.model, test_windows, test_idx, n, config.batch_size,
                                 config.seed + 1, fps)
        z_test = test[0] / test[1]
        stated = stated_coverage(*test, fitted)
        entry = {'raw': {}, 'stated': _coverage_entry(stated, fps, config.horizons_ms)}
        for sd in (1, 2):
            per_frame = coverage_per_frame(z_test, sd)
            entry['raw'][f'{sd}sd'] = _at_horizons(per_frame, fps, config.horizons_ms)
            entry['raw'][f'mean_{sd}sd'] = float(per_frame.mean())
        fit_cover = stated_coverage(*pooled, fitted)
        for p, k_p in fitted['multipliers'].items():
            stated = entry['stated'][f'{p:.4f}']
            stated['fit_mean'] = float(fit_cover[p].mean())
            stated['multiplier'] = _at_horizons(k_p, fps, config.horizons_ms)
        entry['scale'] = _at_horizons(fitted['scale'], fps, config.horizons_ms)
        entry['roughness_exponent'] = fitted['exponent']
        entry['roughness_reference_per_s'] = fitted['reference_per_s']
        result['by_samples'][str(n)] = entry
        result['transfer'][str(n)] = _transfer(parts, labels, pooled, groups, config, fps)
        stored['scale_per_frame'][str(n)] = [float(v) for v in fitted['scale']]
        stored['interval_multipliers'][str(n)] = {
            f'{p:.4f}': [float(v) for v in k_p] for p, k_p in fitted['multipliers'].items()}
        rough['exponent'][str(n)] = fitted['exponent']
        rough['reference_per_s'][str(n)] = fitted['reference_per_s']
    result['selection'] = select_recipe(result['transfer'])
    result['calibration'] = {
        **stored, 'spread_model': config.spread_model, 'multipliers': config.multipliers,
        'fps': fps,
        'roughness': {**rough, 'acceleration_floor_m_s2': uncertainty.ACCELERATION_FLOOR_M_S2,
                      'speed_floor_m_s': uncertainty.SPEED_FLOOR_M_S},
        'fitted_on': list(fit_idx), 'fit_windows': result['fit_windows'],
        'target_1sd': GAUSSIAN_1SD,
        'description': ('sigma_m (per axis) = scale_per_frame[N][t] * spread / sqrt(3) * '
                        '(r / roughness.reference_per_s[N]) ** roughness.exponent[N], r = '
                        'uncertainty.input_roughness_per_s(observed frames, fps); the '
                        'p-interval is forecast +- interval_multipliers[N][p][t] * sigma_m; '
                        'multipliers: pooled (quantiles on the fit windows) or out_of_group '
                        '(on each group under the fit on the others)')}
    if output:
        result['written'] = str(write_calibration(ckpt.path, output, result['calibration']))
    return result


def recipes() -> Tuple[str, ...]:
    """Return the recipe names 'spread_model/multipliers' the selection protocol compares."""
    return tuple(f'{m}/{k}' for m in SPREAD_MODELS for k in MULTIPLIER_OPTIONS)


def _transfer(parts: Mapping[str, Tuple], labels: Mapping[str, np.ndarray], pooled,
              groups: np.ndarray, config: CalibrateConfig, fps: float) -> Dict:
    """
    Return per recipe the stated coverage of fits on part of the fit data.

    {recipe: {'A->B': coverage on source B of the fit on source A (2+ sources),
    'held-out actions': {'mean_deviation', 'max_deviation', 'by_group'}}}:
    each (source, action) group scored with the fit on all other groups,
    out-of-group multipliers among those others only.  A recipe is left out
    of a comparison whose fit part has too few groups for it.  pooled: the
    parts' (errors, sigmas, roughness) concatenated; groups (N,): their
    'source/action' labels.
    """
    out = {}
    names = sorted(set(groups.tolist()))
    for recipe in recipes():
        model, multipliers = recipe.split('/')
        pooled_only = multipliers == 'pooled'
        out[recipe] = {}
        for a, fit_part in parts.items():
            if not pooled_only and len(set(labels[a].tolist())) < 2:
                continue
            fitted = fit_spread(*fit_part, model, config.levels, multipliers,
                                np.asarray(labels[a]))
            for b, score_part in parts.items():
                if b != a:
                    out[recipe][f'{a}->{b}'] = _coverage_entry(
                        stated_coverage(*score_part, fitted), fps, config.horizons_ms)
        if len(names) < (2 if pooled_only else 3):
            continue
        by_group, deviations = {}, []
        for group in names:
            held = groups == group
            fitted = fit_spread(*(a[~held] for a in pooled), model, config.levels,
                                multipliers, groups[~held])
            cover = stated_coverage(*(a[held] for a in pooled), fitted)
            by_group[group] = {f'{p:.4f}': float(c.mean()) for p, c in cover.items()}
            deviations += [abs(float(c.mean()) - p) for p, c in cover.items()]
        out[recipe]['held-out actions'] = {'mean_deviation': float(np.mean(deviations)),
                                           'max_deviation': float(np.max(deviations)),
                                           'by_group': by_group}
    return out


def select_recipe(transfer: Mapping[str, Mapping]) -> Dict[str, Any]:
    """
    Return the protocol's pick among the recipes of `transfer` ({N: _transfer(...)}).

    The least held-out-action mean |deviation| (over groups and levels),
    averaged over N; within 0.1 points, the least max deviation.  {'recipe',
    'scores' {recipe: {'mean_deviation', 'max_deviation'}}}; recipe None if
    no recipe has held-out actions.
    """
    scores = {}
    for recipe in recipes():
        held = [by_recipe[recipe]['held-out actions'] for by_recipe in transfer.values()
                if 'held-out actions' in by_recipe.get(recipe, {})]
        if held and len(held) == len(transfer):
            scores[recipe] = {'mean_deviation': float(np.mean([h['mean_deviation']
                                                               for h in held])),
                              'max_deviation': float(np.max([h['max_deviation']
                                                             for h in held]))}
    if not scores:
        return {'recipe': None, 'scores': scores}
    best = min(round(1000 * s['mean_deviation']) for s in scores.values())
    tied = [r for r, s in scores.items() if round(1000 * s['mean_deviation']) <= best]
    return {'recipe': min(tied, key=lambda r: scores[r]['max_deviation']), 'scores': scores}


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
        lines.append(f"{n:>3s} roughness exponent {entry['roughness_exponent']:.3f}, "
                     f"reference {entry['roughness_reference_per_s']:.3g} /s")
    for n, models in result.get('transfer', {}).items():
        lines.append(f'fit on part of the fit data, N = {n}: mean coverage (%) per stated '
                     f'level; max deviation over levels and horizons (points)')
        for model, pairs in models.items():
            for pair, stated in pairs.items():
                if pair == 'held-out actions':
                    lines.append(f'{n:>3s} {model:<28s} each action held out: mean |deviation| '
                                 f"{100 * stated['mean_deviation']:.1f}, max "
                                 f"{100 * stated['max_deviation']:.1f} points "
                                 f"({len(stated['by_group'])} groups)")
                    continue
                means = ' '.join(f"{100 * v['mean']:5.1f}" for v in stated.values())
                worst = 100 * max(v['max_deviation'] for v in stated.values())
                lines.append(f'{n:>3s} {model:<28s} {pair:<14s} {means}   max dev {worst:4.1f}')
    selection = result.get('selection') or {}
    if selection.get('scores'):
        lines.append('selection: held-out actions, mean |deviation| averaged over N; max '
                     '(points)')
        for recipe, score in selection['scores'].items():
            mark = '  <- protocol pick' if recipe == selection['recipe'] else ''
            lines.append(f"    {recipe:<30s} {100 * score['mean_deviation']:5.1f} "
                         f"{100 * score['max_deviation']:5.1f}{mark}")
        config = result['config']
        lines.append(f"configured: {config['spread_model']}/{config['multipliers']}")
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte represent calibrate --checkpoint C.pt [--output C2.pt] [--json PATH]`."""
    parser = argparse.ArgumentParser(prog='motionte represent calibrate',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', required=True, help='temporal encoder checkpoint')
    parser.add_argument('--config', help='YAML with a calibrate: section '
                        '(config/represent.yaml)')
    parser.add_argument('--output', help='write the checkpoint with the fitted calibration here '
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
