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
`motionte data build` and `motionte data show`: build the CMU dataset cache, or inspect it.

build prints recordings, frames, hours and windows per split and the trials
too short for a window pair; show also prints per-action counts and can
draw a filmstrip PNG of one clip.
"""

import argparse
import dataclasses
import sys
import time

from motionte_ros import paths
from motionte_ros.cli import report_user_error, user_errors
from motionte_ros.config import from_dict, load_yaml, write_json
from motionte_ros.data.dataset import build_dataset, DataConfig, SPLITS


def _config(path) -> DataConfig:
    if path:
        return load_yaml(DataConfig, path)
    default = paths.find_file('config/data.yaml')
    if default is not None:
        return load_yaml(DataConfig, default)
    return from_dict(DataConfig, {})


def format_table(summary: dict) -> str:
    """Render a dataset summary as a plain-text table."""
    lines = [f'{"split":6s} {"subjects":22s} {"recs":>5s} {"frames":>7s} {"hours":>6s} '
             f'{"windows":>7s} {"dropped":>7s} {"drop_fr":>7s}']
    for split in SPLITS:
        s = summary['splits'][split]
        lines.append(f'{split:6s} {",".join(s["subjects"]):22s} {s["recordings"]:5d} '
                     f'{s["frames"]:7d} {s["hours"]:6.3f} {s["windows"]:7d} '
                     f'{s["dropped_short"]["recordings"]:7d} {s["dropped_short"]["frames"]:7d}')
    actions = sorted({a for s in summary['splits'].values() for a in s['actions']})
    lines.append('')
    lines.append(f'{"action":12s} ' + ' '.join(f'{split + " rec/win":>15s}' for split in SPLITS))
    for action in actions:
        cells = []
        for split in SPLITS:
            s = summary['splits'][split]
            recordings = s['actions'].get(action, 0)
            cells.append(f'{recordings:>7d}/{s["window_actions"].get(action, 0):<7d}')
        lines.append(f'{action:12s} ' + ' '.join(f'{c:>15s}' for c in cells))
    lines.append('')
    lines.append(f'fps {summary["fps"]}, windows {summary["input_frames"]} in + '
                 f'{summary["output_frames"]} out, stride {summary["stride_frames"]}, '
                 f'short trials: {summary["short_trials"]}; fingerprint {summary["fingerprint"]}')
    lines.append(f'duplicate copies skipped: {len(summary["duplicates_skipped"])}')
    if 'expmap_decisions' in summary:
        lines += ['', format_expmap_decisions(summary['expmap_decisions'])]
    return '\n'.join(lines)


def format_expmap_decisions(decisions) -> str:
    """Render the exp-map train files' decisions as a Markdown table."""
    lines = ['| file | frames (120 Hz) | decision | reason |', '|---|---|---|---|']
    lines += [f'| {d["name"].split("/")[-1]} | {d["frames_120hz"]} | {d["decision"]} | '
              f'{d["reason"]} |' for d in decisions]
    kept = [d for d in decisions if d['decision'] == 'kept']
    lines.append(f'kept {len(kept)} of {len(decisions)} exp-map train files, '
                 f'{sum(d["frames_120hz"] for d in kept) / 120.0:.1f} s at 120 Hz')
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte data build|show ...`."""
    parser = argparse.ArgumentParser(prog='motionte data', description=__doc__.splitlines()[1])
    sub = parser.add_subparsers(dest='command', required=True)
    build = sub.add_parser('build', help='read all CMU trials and write the cache')
    show = sub.add_parser('show', help='print the dataset summary; draw a clip')
    for p in (build, show):
        p.add_argument('--config', default='', help='DataConfig YAML (default config/data.yaml)')
        p.add_argument('--json', default='', metavar='PATH', help='write the summary as JSON')
        p.add_argument('--formats', nargs='+', metavar='FORMAT',
                       help="the config's formats replaced, e.g. amc bvh expmap")
    build.add_argument('--no-cache', action='store_true', help='rebuild, ignoring the cache')
    show.add_argument('--png', default='', metavar='PATH', help='filmstrip PNG of a clip')
    show.add_argument('--clip', default='', help="clip name, e.g. 'cmu/07_03' (default: first)")
    show.add_argument('--panels', type=int, default=8, help='frames in the filmstrip')
    args = parser.parse_args(argv)

    try:
        return _run(args)
    except user_errors() as e:
        return report_user_error('motionte data', e)


def _run(args) -> int:
    config = _config(args.config)
    if args.formats:
        config = dataclasses.replace(config, formats=tuple(args.formats))
    start = time.perf_counter()
    dataset = build_dataset(config, progress=sys.stderr.isatty(),
                            use_cache=not getattr(args, 'no_cache', False))
    elapsed_s = time.perf_counter() - start
    summary = dataset.summary()
    summary['elapsed_s'] = elapsed_s
    print(format_table(summary))
    print(f'{args.command} took {elapsed_s:.2f} s')
    if args.command == 'show' and args.png:
        names = [r.name for r in dataset.recordings]
        name = args.clip or names[0]
        if name not in names:
            raise ValueError(f'--clip {name}: no such clip; some are {names[:5]}')
        recording = dataset.recordings[names.index(name)]
        from motionte_ros.data.filmstrip import draw_filmstrip
        draw_filmstrip(recording.absolute_positions_m(), recording.fps, args.panels,
                       title=f'{name} ({recording.action}, {recording.split})', path=args.png)
        print(f'wrote {args.png}')
    if args.json:
        write_json(args.json, summary)
    return 0


if __name__ == '__main__':
    sys.exit(main())
