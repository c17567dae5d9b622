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
Every node's parameters in one place: name -> (default, ParameterDescriptor).

Defaults come from ``config/<node>.yaml`` (:func:`~salience_ros.io.parameters.default_parameters`),
ranges and choices from :data:`~salience_ros.io.parameters.RANGES`; :func:`~.toolkit.fixed` is a
read-only descriptor, :func:`~.toolkit.descriptor` a live one. The README's node tables are
held to these (``test/integration/test_readme_tables.py``).
"""

from __future__ import annotations

from .toolkit import descriptor, fixed
from ..io.image_messages import DEFAULT_MAX_PIXELS
from ..io.parameters import default_parameters, RANGES

__all__ = ['camera_node', 'learner_node', 'replay_node', 'seqslam_node', 'seqslam_node_outputs']


def camera_node() -> dict:
    """camera_node's parameters: name -> (default, descriptor)."""
    d = default_parameters('camera_node')
    r = RANGES['camera_node']
    return {
        'input_topic': (
            d['input_topic'],
            descriptor(
                "camera topic to subscribe (relative: in the node's namespace)", read_only=True
            ),
        ),
        'input_type': (
            d['input_type'],
            descriptor(
                'image: sensor_msgs/Image; compressed: sensor_msgs/CompressedImage (jpeg/png)',
                read_only=True,
                constraints='image or compressed',
            ),
        ),
        'output_topic': (
            d['output_topic'],
            descriptor('processed frame topic (mono8)', read_only=True),
        ),
        'input_depth': (
            int(d.get('input_depth', 10)),
            descriptor(
                'queue depth of the camera subscription (best effort; qos_overrides may change '
                'it)',
                read_only=True,
                integer=r['input_depth'],
            ),
        ),
        # fixed: seqslam_node's map holds frames of one size (a change would skip every frame)
        'frame_width': (
            int(d['frame_width']),
            fixed('processed frame width in pixels', integer=r['frame_width']),
        ),
        'frame_height': (
            int(d['frame_height']),
            fixed('processed frame height in pixels', integer=r['frame_height']),
        ),
        'patch_side': (
            int(d['patch_side']),
            descriptor(
                'patch normalisation side in processed pixels; 0 = off', integer=r['patch_side']
            ),
        ),
        'roi': (
            [int(v) for v in d['roi']],
            descriptor(
                'crop [x, y, width, height] in input pixels before resizing; width or height 0 = '
                'no crop',
                constraints='4 integers >= 0',
            ),
        ),
        'max_pixels': (
            int(d.get('max_pixels', DEFAULT_MAX_PIXELS)),
            descriptor(
                'input images larger than this many pixels are refused', integer=r['max_pixels']
            ),
        ),
        **input_timeout('camera_node', 'images'),
    }


def input_timeout(node: str, what: str) -> dict:
    """Return ``node``'s ``input_timeout`` parameter (its /diagnostics status's ERROR rule)."""
    return {
        'input_timeout': (
            float(default_parameters(node)['input_timeout']),
            fixed(
                f'/diagnostics: ERROR when no {what} came for this many seconds (steady clock) '
                'after some had come; 0 = never',
                floating=RANGES[node]['input_timeout'],
            ),
        )
    }


def seqslam_node() -> dict:
    """seqslam_node's parameters: name -> (default, descriptor)."""
    d = default_parameters('seqslam_node')
    r = RANGES['seqslam_node']

    return {
        'frame_topic': (d['frame_topic'], fixed('processed frames (mono8) to match')),
        **input_timeout('seqslam_node', 'frames'),
        'mode': (
            d['mode'],
            fixed(
                'localise: match against the map; map: match earlier frames, then store',
                constraints='localise or map',
            ),
        ),
        'reference_frames': (
            int(d['reference_frames']),
            fixed(
                'localise: the first N frames become templates before matching starts',
                integer=r['reference_frames'],
            ),
        ),
        'exclude_recent': (
            int(d['exclude_recent']),
            descriptor(
                'map mode: the most recent templates (frames) never matched',
                integer=r['exclude_recent'],
            ),
        ),
        'ds': (int(d['ds']), fixed('sequence length in frames', integer=r['ds'])),
        'vmin': (
            float(d['vmin']),
            fixed('slowest speed ratio searched (templates per frame)', floating=r['vmin']),
        ),
        'vmax': (
            float(d['vmax']),
            fixed('fastest speed ratio searched (templates per frame)', floating=r['vmax']),
        ),
        'contrast_window': (
            int(d['contrast_window']),
            fixed(
                'local contrast enhancement window in templates (0 = off)',
                integer=r['contrast_window'],
            ),
        ),
        'contrast_std_floor': (
            float(d['contrast_std_floor']),
            fixed(
                "local std floor as a fraction of the column's median local std",
                floating=r['contrast_std_floor'],
            ),
        ),
        'exclusion_radius': (
            int(d['exclusion_radius']),
            fixed(
                'templates either side of the best skipped when finding the runner-up',
                integer=r['exclusion_radius'],
            ),
        ),
        'offsets_deg': (
            [float(v) for v in d['offsets_deg']],
            fixed(
                'horizontal comparison offsets in degrees of a panorama; [0.0] for a forward '
                'camera'
            ),
        ),
        'match_threshold': (
            float(d['match_threshold']),
            descriptor(
                'accept a match when its score (margin, higher is better) is at least this',
                floating=r['match_threshold'],
            ),
        ),
        'template_learning': (
            bool(d['template_learning']),
            fixed('store a frame as a template only if none is within novelty_threshold'),
        ),
        'novelty_threshold': (
            float(d['novelty_threshold']),
            fixed(
                'template learning threshold: mean |difference| in patch std units',
                floating=r['novelty_threshold'],
            ),
        ),
        'search_radius': (
            int(d['search_radius']),
            fixed(
                'while localised, compare only this many templates either side of the predicted '
                'place (0 = always '
                'the whole map)',
                integer=r['search_radius'],
            ),
        ),
        'track_threshold': (
            float(d['track_threshold']),
            fixed(
                'a match scoring at least this keeps the robot localised for the local search',
                floating=r['track_threshold'],
            ),
        ),
        'mask_rows': (int(d['mask_rows']), fixed('region grid rows', integer=r['mask_rows'])),
        'mask_cols': (int(d['mask_cols']), fixed('region grid columns', integer=r['mask_cols'])),
        'mask': (
            [float(v) for v in d['mask']],
            descriptor(
                'region weights, row-major, mask_rows x mask_cols doubles',
                constraints='finite, >= 0, not all zero, length mask_rows*mask_cols (write '
                'floats: 1.0 not 1)',
            ),
        ),
        'mask_file': (
            str(d['mask_file']),
            descriptor('region weights from .npy/.yaml; overrides mask when set'),
        ),
        'map_path': (
            str(d['map_path']),
            fixed(
                'template map (.npz): loaded at start, saved on ~/save_map and '
                'at shutdown; empty = none'
            ),
        ),
        'map_load_failure': (
            str(d.get('map_load_failure', 'refuse')),
            fixed(
                'a map_path that exists but cannot be read: refuse (exit with the reason) or '
                'empty (start a new map)',
                constraints='refuse or empty',
            ),
        ),
        'map_save_period': (
            float(d.get('map_save_period', 0.0)),
            fixed(
                'seconds between saves of the map to map_path while it changes (0 = only on '
                '~/save_map and at '
                'shutdown); after a SIGKILL only what was saved survives',
                floating=r['map_save_period'],
                constraints='needs map_path when > 0',
            ),
        ),
    }


def replay_node() -> dict:
    """replay_node's parameters: name -> (default, descriptor)."""
    d = default_parameters('replay_node')
    r = RANGES['replay_node']

    return {
        'bag_path': (
            str(d['bag_path']),
            fixed(
                'rosbag2 bag directory (with metadata.yaml) or a single .mcap/.db3 file',
                constraints='must name an existing bag',
            ),
        ),
        'rate': (
            float(d['rate']),
            fixed('playback speed factor; 1.0 keeps the recorded timing', floating=r['rate']),
        ),
        # [''] is how an empty string array is written (and declared): all topics, no remaps
        'topics': (
            [str(t) for t in d['topics']] or [''],
            fixed(
                'topics to play; empty = all topics of the bag',
                constraints='each must be a topic of the bag',
            ),
        ),
        'remap': (
            [str(r) for r in d['remap']] or [''],
            fixed(
                "topic remappings 'from:=to' applied to the published topics",
                constraints="each 'from:=to', from in the bag",
            ),
        ),
        'start_offset': (
            float(d['start_offset']),
            fixed('skip this many seconds from the start of the bag', floating=r['start_offset']),
        ),
        'loop': (bool(d['loop']), fixed('play the bag again and again')),
        'publish_clock': (
            bool(d['publish_clock']),
            fixed(
                'publish rosgraph_msgs/Clock on /clock with the bag time (at each message and at '
                '100 Hz between)'
            ),
        ),
        'wait_for_subscribers': (
            float(d['wait_for_subscribers']),
            fixed(
                'seconds to wait before the first message until every played topic has a '
                'subscriber; '
                '0 = do not wait',
                floating=r['wait_for_subscribers'],
            ),
        ),
        'qos_depth': (
            int(d['qos_depth']),
            fixed('keep-last depth of the reliable, volatile publishers', integer=r['qos_depth']),
        ),
    }


def learner_node() -> dict:
    """learner_node's parameters: name -> (default, descriptor)."""
    d = default_parameters('learner_node')
    r = RANGES['learner_node']

    return {
        'frame_topic': (d['frame_topic'], fixed('processed frames (mono8)')),
        **input_timeout('learner_node', 'frames'),
        'supervision': (
            d['supervision'],
            fixed(
                "ground_truth (positions on ground_truth_topic) or loop_closure (the target's own "
                'confident loop closures on candidates_topic, no ground truth; localise or map '
                'mode)',
                constraints='ground_truth or loop_closure',
            ),
        ),
        'candidates_topic': (
            d['candidates_topic'],
            fixed("loop_closure: the target's best candidate per query frame (PointStamped)"),
        ),
        'confident_neighbours': (
            int(d['confident_neighbours']),
            fixed(
                'loop_closure: an accepted match is confident when this many queries each side '
                'were accepted on one line through it at the matcher speeds',
                integer=r['confident_neighbours'],
            ),
        ),
        'min_loop_frames': (
            int(d['min_loop_frames']),
            fixed(
                'loop_closure, map mode: the guard counts only confident loop closures of at '
                "least this many frames (its query's frame less the template's); all train "
                "(0: any the matcher's exclude_recent lets it meet)",
                integer=r['min_loop_frames'],
            ),
        ),
        'loop_closure_tolerance': (
            float(d['loop_closure_tolerance']),
            descriptor(
                'loop_closure: a template within this many templates of the confident match is '
                'correct (training and validation)',
                floating=r['loop_closure_tolerance'],
            ),
        ),
        'ground_truth_topic': (
            d['ground_truth_topic'],
            fixed('ground-truth positions (best effort unless qos_overrides say otherwise)'),
        ),
        'ground_truth_type': (
            d['ground_truth_type'],
            fixed(
                'pose (geometry_msgs/PoseStamped), odometry (nav_msgs/Odometry) or navsatfix '
                '(sensor_msgs/NavSatFix, '
                'converted to local metres)',
                constraints='pose, odometry or navsatfix',
            ),
        ),
        'pairing_tolerance': (
            float(d['pairing_tolerance']),
            fixed(
                "seconds between a frame's stamp and its ground truth's",
                floating=r['pairing_tolerance'],
            ),
        ),
        'ground_truth_wait': (
            float(d['ground_truth_wait']),
            fixed(
                'seconds (node clock) a frame waits for its ground truth before it is dropped '
                'from learning',
                floating=r['ground_truth_wait'],
            ),
        ),
        'reference_frames': (
            int(d['reference_frames']),
            fixed(
                'the first N frames with a position become the templates',
                integer=r['reference_frames'],
            ),
        ),
        'match_tolerance_m': (
            float(d['match_tolerance_m']),
            descriptor(
                'a template within this many metres of the frame is a correct match (training and '
                'validation)',
                floating=r['match_tolerance_m'],
            ),
        ),
        'mask_rows': (int(d['mask_rows']), fixed('region grid rows', integer=r['mask_rows'])),
        'mask_cols': (int(d['mask_cols']), fixed('region grid columns', integer=r['mask_cols'])),
        'validation_frames': (
            int(d['validation_frames']),
            fixed(
                "the most recent N frames with ground truth are the guard's validation window, "
                'never trained on; '
                'leaving it, a frame joins the replay store (the guard needs more than the '
                "target's ds)",
                integer=r['validation_frames'],
            ),
        ),
        'replay_capacity': (
            int(d['replay_capacity']),
            fixed(
                'frames kept for experience replay (the oldest replaced first)',
                integer=r['replay_capacity'],
            ),
        ),
        'training_rate': (
            float(d['training_rate']),
            descriptor(
                'UCS training iterations per second of wall-clock time, each on a frame drawn at '
                'random from the '
                'replay store, whatever the frame rate (0 = no training)',
                floating=r['training_rate'],
            ),
        ),
        'update_period': (
            float(d['update_period']),
            descriptor(
                'seconds (node clock) between guard evaluations; a clear winner is pushed to the '
                'SeqSLAM node '
                '(0 = never)',
                floating=r['update_period'],
            ),
        ),
        'guard_margin': (
            float(d['guard_margin']),
            descriptor(
                "a blend is pushed only when its validation AUC beats the mask in force's by this "
                'much',
                floating=r['guard_margin'],
            ),
        ),
        'salience_source': (
            d['salience_source'],
            fixed(
                'the weights the guard blends towards: ucs (the UCS learner, from the correct '
                "templates) or adjacency (loop_closure, map mode: from the frames' order alone, "
                'each frame against the two before it and the frames the target meets)',
                constraints='ucs or adjacency',
            ),
        ),
        'placement_controls': (
            int(d['placement_controls']),
            fixed(
                'a push must also beat this many controls, the learned weights on other regions '
                '(a random permutation each) blended alike, on the validation objective (0 = no '
                'controls)',
                integer=r['placement_controls'],
            ),
        ),
        'target_node': (
            d['target_node'],
            fixed(
                "node whose 'mask' parameter receives the guarded mask (relative: in this node's "
                "namespace); its SeqSLAM parameters (ds, vmin, ...) are the validation's"
            ),
        ),
        'mask_topic': (
            d['mask_topic'],
            fixed("the target's mask in force (latched Float32MultiArray)"),
        ),
        'min_training_frames': (
            int(d['min_training_frames']),
            descriptor(
                'training iterations of the population (replayed frames, a frame may be drawn '
                "again; a resumed population's count; salience_source adjacency: frames in "
                'order) before the guard first runs; also the window of settle_change',
                integer=r['min_training_frames'],
            ),
        ),
        'settle_change': (
            float(d['settle_change']),
            descriptor(
                'warm-up: the guard first runs once the learned weights moved at most this much '
                'per region (mean '
                'absolute change) over the last min_training_frames iterations (1 = no warm-up)',
                floating=r['settle_change'],
            ),
        ),
        'max_mask_step': (
            float(d['max_mask_step']),
            descriptor(
                'a push changes the mask in force by at most this much per region (mean absolute '
                'change, masks '
                'scaled to a maximum of 1): a larger winner is approached in steps, each no worse '
                'on validation '
                '(1 = no limit)',
                floating=r['max_mask_step'],
            ),
        ),
        'seed': (int(d['seed']), fixed('UCS and replay random seed', integer=r['seed'])),
        'niceness': (
            int(d['niceness']),
            fixed(
                "added to the process's nice value at start, so that when the CPU is short the "
                'matching pipeline '
                '(camera, seqslam) gets it before the learner (0 = as started)',
                integer=r['niceness'],
            ),
        ),
        'population_path': (
            d['population_path'],
            fixed(
                '.npz population and learned mask: loaded at start, saved at shutdown; empty = '
                'none'
            ),
        ),
    }


def seqslam_node_outputs() -> dict:
    """
    Return seqslam_node's template-pose and match-output parameters.

    Name -> (default, descriptor).
    """
    d = default_parameters('seqslam_node')
    r = RANGES['seqslam_node']

    return {
        'pose_topic': (
            str(d['pose_topic']),
            fixed(
                'poses recorded for each stored template, paired by stamp; empty = no poses (no '
                'place_match/pose, no markers)'
            ),
        ),
        'pose_type': (
            str(d['pose_type']),
            fixed(
                'pose (geometry_msgs/PoseStamped), odometry (nav_msgs/Odometry) or navsatfix '
                '(sensor_msgs/NavSatFix, local east/north metres)',
                constraints='pose, odometry or navsatfix',
            ),
        ),
        'pose_tolerance': (
            float(d['pose_tolerance']),
            fixed("seconds between a frame's stamp and its pose's", floating=r['pose_tolerance']),
        ),
        'pose_sigma_floor': (
            float(d['pose_sigma_floor']),
            descriptor(
                'place_match/pose: the smallest position standard deviation in metres (the '
                "covariance's "
                'spread is at least this)',
                floating=r['pose_sigma_floor'],
            ),
        ),
    }
