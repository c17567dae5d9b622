# Copyright 2026 The salience_ros authors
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
SeqSLAM node: processed frames in, matched template indices out (on relative names).

``salience/frame`` in, ``place_match`` and ``place_match/candidates`` out.

Every name is relative (``-r __ns:=/robot1`` moves them all, ``-r place_match:=...`` one), the
service is private (``~/save_map``); health goes to ``/diagnostics`` every second.

Output contract (geometry_msgs/msg/PointStamped, one message per query frame):

* ``header``: the query frame's header (stamp and frame_id as the camera gave them);
* ``point.x``: matched template index (0-based, order the templates were stored);
* ``point.y``: match score, the distinctiveness margin (>= 0, higher is better), or NaN for a
  partial sequence (fewer than ``ds`` frames of evidence: the first ds - 1 query frames, a path
  off the start of the map, a far winner right after the local search fell back to the full one);
* ``point.z``: query frame index (0-based, counting the frames this node matched).

``place_match`` carries the accepted matches (a full sequence and score >= ``match_threshold``:
never a NaN ``point.y``), ``place_match/candidates`` every query frame's best candidate,
accepted or not (a partial one with its best-guess template and ``point.y`` NaN).

Input that is not a frame of this node's map is skipped, counted and logged with its reason
(at most every 5 s per kind): an encoding other than mono8 (a float ``32FC1``/``64FC1`` frame,
the only kind that can hold NaN, is reported with its count of NaN/inf values), a size other
than the map's, a malformed message.

Stamps: frames are matched in arrival order, which is the sequence SeqSLAM searches; the stamp
is only carried through to the output header.  A frame whose stamp is equal to (duplicate) or
older than (out of order) the previous frame's is still matched, stored and answered like any
other (one candidate per query frame, nothing lost), and counted and logged as a warning (at
most every 5 s per kind), e.g. when a bag is looped or two sources publish on the topic.

Persistence: with ``map_path`` the templates are saved atomically on ``~/save_map``, at
shutdown and, with ``map_save_period`` > 0, every that many seconds when they changed, so a
SIGKILL loses at most the last period's templates.
"""

from __future__ import annotations

# First: a Ctrl-C during the imports below ends the process quietly.
from .stopping import quiet_imports

quiet_imports(__name__)

import math  # noqa: E402, I100
import sys  # noqa: E402
import time  # noqa: E402

from geometry_msgs.msg import PointStamped  # noqa: E402
import numpy as np  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import Image  # noqa: E402
from std_msgs.msg import Float32MultiArray  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from . import declarations  # noqa: E402
from .match_outputs import MatchOutputs  # noqa: E402
from .toolkit import (  # noqa: E402
    final_log,
    FRAMES,
    LATCHED,
    mask_message,
    match_message,
    NodeDiagnostics,
    RELIABLE,
    run,
    ThrottledWarnings,
    ValidatedParameters,
)
from ..core.regions import RegionGrid, validate_mask  # noqa: E402
from ..core.seqslam import SeqSLAMMatcher  # noqa: E402
from ..io.image_messages import mono8_frame, WrongSizeError  # noqa: E402
from ..io.maps import load_map, MapError, MapNotFoundError, save_map, TemplateMap  # noqa: E402
from ..io.parameters import CHOICES, mask_from_file, seqslam_options, SettingsError  # noqa: E402
from ..io.positions import stamp_ns  # noqa: E402

NAME = 'seqslam_node'
#: A kind of skipped frame / stamp warning is logged at most once per this many seconds.
LOG_INTERVAL_S = 5.0


class SeqSLAMNode(Node):
    """
    Online SeqSLAM over the frames of ``frame_topic``.

    See the module doc for the output contract.
    """

    def __init__(self) -> None:
        super().__init__(NAME)
        self._matcher: SeqSLAMMatcher | None = None
        self._stamps: list[int] = []
        self._frames = 0
        self._queries = 0
        self._accepted = 0
        self._skipped = ThrottledWarnings(self.get_logger(), interval_s=LOG_INTERVAL_S)
        self._last_stamp: int | None = None
        self._stamp_warnings = ThrottledWarnings(self.get_logger(), interval_s=LOG_INTERVAL_S)
        self._saved_count = -1
        self._match_seconds = 0.0
        self._parameter_guard = ValidatedParameters(
            self, validate=self._validate, apply=self._apply
        )
        values = self._parameter_guard.declare(
            {**declarations.seqslam_node(), **declarations.seqslam_node_outputs()}
        )
        self._settings = values
        self._mask = self._mask_from(
            values['mask'], values['mask_file'], values['mask_rows'], values['mask_cols']
        )
        self._mask_source = 'mask_file' if values['mask_file'] else 'mask'
        self._match_publisher = self.create_publisher(PointStamped, 'place_match', RELIABLE)
        self._candidate_publisher = self.create_publisher(
            PointStamped, 'place_match/candidates', RELIABLE
        )
        self._mask_publisher = self.create_publisher(Float32MultiArray, 'salience/mask', LATCHED)
        self._outputs = MatchOutputs(self, values)
        self._load_map(values['map_path'], values['map_load_failure'])
        self._publish_mask()
        self.create_service(Trigger, '~/save_map', self._on_save_map)
        frames = self.create_subscription(Image, values['frame_topic'], self._on_frame, FRAMES)
        self.diagnostics = NodeDiagnostics(
            self, expects='frames', timeout_s=values['input_timeout'], values=self._figures
        )
        self.create_timer(10.0, self._log_statistics)
        if values['map_save_period'] > 0:
            self.create_timer(values['map_save_period'], self._periodic_save)
        self.get_logger().info(
            f'ready: {frames.topic_name} -> {self._match_publisher.topic_name}, '
            f'{self._candidate_publisher.topic_name}, mode {values["mode"]}, ds {values["ds"]}, '
            f'{self.template_count} templates, reference_frames {values["reference_frames"]}, '
            f'mask {values["mask_rows"]}x{values["mask_cols"]}'
        )

    # -- parameters ------------------------------------------------------
    def _value(self, name: str, changes: dict):
        if name in changes:
            return changes[name]
        return self.get_parameter(name).value if self.has_parameter(name) else None

    @staticmethod
    def _mask_from(mask, mask_file: str, rows: int, cols: int) -> np.ndarray:
        """
        Return the mask in force.

        ``mask_file``'s (a flat list or a rows x cols table) when set, else ``mask``.
        """
        weights = mask_from_file(mask_file, rows=rows, cols=cols) if mask_file else mask
        return validate_mask(weights, regions=rows * cols)

    def _validate(self, changes: dict) -> str | None:
        if MatchOutputs.problem(changes):
            return MatchOutputs.problem(changes)
        if 'mode' in changes and changes['mode'] not in CHOICES[NAME]['mode']:
            return f"mode must be 'localise' or 'map', got {changes['mode']!r}"
        if (
            'map_load_failure' in changes
            and changes['map_load_failure'] not in CHOICES[NAME]['map_load_failure']
        ):
            return (
                "map_load_failure must be 'refuse' or 'empty', got "
                f'{changes["map_load_failure"]!r}'
            )
        if 'map_save_period' in changes:
            period = changes['map_save_period']
            if not math.isfinite(period) or period < 0:
                return f'map_save_period must be a finite number of seconds >= 0, got {period}'
            if period > 0 and not self._value('map_path', changes):
                return 'map_save_period > 0 needs a map_path to save to'
        vmin, vmax = self._value('vmin', changes), self._value('vmax', changes)
        if vmin is not None and vmax is not None and vmin > vmax:
            return f'vmin {vmin} must not exceed vmax {vmax}'
        rows, cols = self._value('mask_rows', changes), self._value('mask_cols', changes)
        if rows is None or cols is None:
            return None
        if 'mask' in changes or ('mask_file' in changes and changes['mask_file']):
            try:
                self._mask_from(
                    changes.get('mask', self._value('mask', changes)),
                    changes.get('mask_file', '') if 'mask_file' in changes else '',
                    rows,
                    cols,
                )
            except (ValueError, SettingsError) as error:
                guard = getattr(self, '_parameter_guard', None)
                kept = '' if guard is None or guard.declaring else ', old mask kept'
                return f'mask rejected{kept}: {error}'
        return None

    def _apply(self, changes: dict) -> None:
        if 'mask' in changes or 'mask_file' in changes:
            mask_file = self.get_parameter('mask_file').value
            source = 'mask' if 'mask' in changes else 'mask_file'
            now_s = self.get_clock().now().nanoseconds / 1e9
            self._mask_source = f'{source} (set at {now_s:.1f} s)'
            self._mask = self._mask_from(
                self.get_parameter('mask').value,
                mask_file if source == 'mask_file' else '',
                self._settings['mask_rows'],
                self._settings['mask_cols'],
            )
            if self._matcher is not None:
                self._matcher.set_mask(self._mask)
            self._publish_mask()
            self.get_logger().info(
                f'mask updated from {source}: {np.round(self._mask, 3).tolist()}'
            )
        for name in ('match_threshold', 'exclude_recent', 'pose_sigma_floor'):
            if name in changes:
                self._settings[name] = changes[name]

    # -- map -------------------------------------------------------------
    @property
    def template_count(self) -> int:
        return 0 if self._matcher is None else self._matcher.template_count

    def _make_matcher(self, height: int, width: int) -> SeqSLAMMatcher:
        v = self._settings
        grid = RegionGrid(height, width, rows=v['mask_rows'], cols=v['mask_cols'])
        return SeqSLAMMatcher(grid, options=seqslam_options(v, width=width), mask=self._mask)

    def _load_map(self, path: str, on_failure: str) -> None:
        if not path:
            return
        try:
            loaded = load_map(path)
        except MapNotFoundError:
            self.get_logger().info(f'no map at {path} yet: starting an empty one')
            return
        except MapError as error:
            if on_failure == 'refuse':
                raise ValueError(
                    f'{error} (set map_load_failure:=empty to start a new map instead)'
                ) from None
            self.get_logger().error(f"{error}; map_load_failure is 'empty': starting a new map")
            return
        if (loaded.rows, loaded.cols) != (
            self._settings['mask_rows'],
            self._settings['mask_cols'],
        ):
            self.get_logger().warning(
                f'map {path} was made with a {loaded.rows}x{loaded.cols} grid; '
                f"using this node's {self._settings['mask_rows']}x{self._settings['mask_cols']}"
            )
        self._matcher = self._make_matcher(*loaded.templates.shape[1:])
        self._matcher.load_templates(loaded.templates)
        self._stamps = loaded.stamps_ns.tolist()
        self._outputs.load(loaded.poses, loaded.pose_frames, len(self._stamps), loaded.geo_origin)
        self._saved_count = loaded.templates.shape[0]
        self.get_logger().info(f'loaded {loaded.templates.shape[0]} templates from {path}')

    def save(self) -> str:
        path = self._settings['map_path']
        if not path:
            raise ValueError('map_path is empty: nowhere to save')
        if self._matcher is None:
            raise ValueError('no frames seen yet: nothing to save')
        count = self._matcher.template_count
        save_map(
            path,
            TemplateMap(
                self._matcher.templates(),
                self._settings['mask_rows'],
                self._settings['mask_cols'],
                np.asarray(self._stamps, dtype=np.int64),
                **self._pose_fields(),
            ),
        )
        self._saved_count = count
        return f'saved {count} templates to {path}'

    def _pose_fields(self) -> dict:
        """Return the map's pose fields (template poses, their frames, the NavSatFix origin)."""
        poses = self._outputs.poses
        return {
            'poses': poses.poses(),
            'pose_frames': tuple(poses.frame_ids()),
            'geo_origin': self._outputs.projection.origin,
        }

    def _periodic_save(self) -> None:
        if self._matcher is None or self._matcher.template_count == self._saved_count:
            return  # nothing new since the last save
        try:
            self.get_logger().info(f'{self.save()} (periodic)')
        except (ValueError, OSError) as error:
            self.get_logger().error(
                f'periodic map save failed: {error}', throttle_duration_sec=LOG_INTERVAL_S
            )

    def _on_save_map(self, request, response):
        try:
            response.message = self.save()
            response.success = True
            self.get_logger().info(response.message)
        except (ValueError, OSError) as error:
            response.success, response.message = False, f'map not saved: {error}'
            self.get_logger().error(response.message)
        return response

    # -- frames ----------------------------------------------------------
    def _publish_mask(self) -> None:
        self._mask_publisher.publish(
            mask_message(
                self._mask.astype(np.float32).tolist(),
                rows=self._settings['mask_rows'],
                cols=self._settings['mask_cols'],
            )
        )

    def _figures(self) -> dict:
        ms = 1000.0 * self._match_seconds / max(self._queries, 1)
        return {
            'templates': self.template_count,
            'queries': self._queries,
            'accepted': self._accepted,
            'duplicate_stamps': self._stamp_warnings.counts['duplicate'],
            'out_of_order_stamps': self._stamp_warnings.counts['out of order'],
            'ms_per_query': f'{ms:.2f}',
            'mask': np.round(self._mask, 3).tolist(),
            'mask_source': self._mask_source,
            'mode': self._settings['mode'],
        }

    def _on_frame(self, message: Image) -> None:
        self.diagnostics.received()
        try:
            frame = mono8_frame(message)
            if self._matcher is None:
                self._matcher = self._make_matcher(*frame.shape)
            grid = self._matcher.grid
            if frame.shape != (grid.height, grid.width):
                raise WrongSizeError(
                    f"frame is {frame.shape[1]}x{frame.shape[0]}, the map's are "
                    f'{grid.width}x{grid.height}'
                )
        except ValueError as error:  # ImageMessageError (one class per kind) or the core's reason
            skipped = self._skipped
            self.diagnostics.skip(ThrottledWarnings.kind_of(error))
            skipped.warn_error(
                error,
                lambda count, error=error: (
                    f'skipped frame ({skipped.total} so far, {count} like it): {error}'
                ),
            )
            return
        stamp = stamp_ns(message.header)
        if self._last_stamp is not None and stamp <= self._last_stamp:
            kind = 'duplicate' if stamp == self._last_stamp else 'out of order'
            previous = self._last_stamp
            self._stamp_warnings.warn(
                kind,
                lambda count: (
                    f'frame stamp {stamp / 1e9:.9f} is '
                    f'{"equal to" if kind == "duplicate" else "older than"} the '
                    f'previous {previous / 1e9:.9f} ({kind}, {count} so far): matched in arrival '
                    'order'
                ),
            )
        self._last_stamp = stamp
        self._frames += 1
        if (
            self._settings['mode'] == 'localise'
            and self._frames <= self._settings['reference_frames']
        ):
            self._store(frame, stamp)
            self.diagnostics.sent(stamp)
            return
        start = time.perf_counter()
        exclude = self._settings['exclude_recent'] if self._settings['mode'] == 'map' else 0
        match = self._matcher.match(frame, exclude_recent=exclude)
        self._match_seconds += time.perf_counter() - start
        query_index = self._queries
        self._queries += 1
        if match is not None:
            result = match_message(
                message.header,
                template_index=match.template_index,
                score=match.score,
                query_index=query_index,
            )
            self._candidate_publisher.publish(
                result
            )  # a partial match: point.y NaN, a candidate only
            if not match.partial and match.score >= self._settings['match_threshold']:
                self._accepted += 1
                self._match_publisher.publish(result)
                self._outputs.matched(message.header, frame, match, self._matcher)
        if self._settings['mode'] == 'map':
            self._store(frame, stamp)
        self.diagnostics.sent(stamp)

    def _store(self, frame: np.ndarray, stamp: int) -> None:
        index, created = self._matcher.learn_template(frame)
        if created:
            self._stamps.append(stamp)
            self._outputs.stored(stamp)

    def _log_statistics(self) -> None:
        final_log(self, 'info', self._statistics())

    def _statistics(self) -> str:
        ms = 1000.0 * self._match_seconds / max(self._queries, 1)
        return (
            f'statistics at t={self.get_clock().now().nanoseconds / 1e9:.1f} s: {self._frames} '
            f'frames, {self.template_count} templates, {self._queries} queries, {self._accepted} '
            f'accepted, {self._skipped.total} skipped, {self._stamp_warnings.counts["duplicate"]} '
            'duplicate '
            f'and {self._stamp_warnings.counts["out of order"]} out-of-order stamps, {ms:.2f} '
            'ms/query'
        )

    def destroy_node(self) -> None:
        if self._settings.get('map_path') and self._matcher is not None:
            try:
                final_log(self, 'info', self.save())
            except (ValueError, OSError) as error:
                final_log(self, 'error', f'map not saved at shutdown: {error}')
        self._log_statistics()  # also after SIGINT (then to stderr)
        super().destroy_node()


def main(argv=None) -> int:
    return run(SeqSLAMNode, argv, name=NAME)


if __name__ == '__main__':
    sys.exit(main())
