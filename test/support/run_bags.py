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
Small real bags for `salience-ros run` tests, cut from the bundled demo route.

No shared data needed.

:func:`demo_slice` writes ``count`` frames of ``bags/demo_route`` from frame ``first`` on (the
first traverse is frames 0-299, the second, foggy one 300-599), with their ``/ground_truth/pose``
(metres) unless ``poses=False``; the frames listed in ``bogus`` get an unknown image encoding, so
camera_node logs and skips them (frames lost before the matcher, at any replay rate).
"""

from __future__ import annotations

from pathlib import Path

from salience_ros.io.bags import jazzy_typestore, open_bag, write_bag

from .paths import REPO_ROOT

DEMO_BAG = REPO_ROOT / 'bags' / 'demo_route'
IMAGE_TOPIC = '/camera/image_raw'
POSE_TOPIC = '/ground_truth/pose'


def demo_slice(
    out: Path,
    first: int,
    count: int,
    *,
    poses: bool = True,
    images: bool = True,
    bogus: tuple[int, ...] = (),
) -> Path:
    """
    Write frames ``first`` .. ``first + count - 1`` of the demo route as a bag at ``out``.

    Returns ``out``.

    ``bogus``: indices (within the slice) of frames whose encoding becomes ``bogus``.
    """
    store = jazzy_typestore()
    with open_bag(DEMO_BAG) as bag:
        messages = list(bag.messages([IMAGE_TOPIC, POSE_TOPIC]))
    stamps = sorted({stamp for topic, _, stamp, _ in messages if topic == IMAGE_TOPIC})
    chosen = {stamp: index for index, stamp in enumerate(stamps[first:first + count])}
    kept = []
    for topic, msgtype, stamp, raw in messages:
        if (
            stamp not in chosen
            or (topic == POSE_TOPIC and not poses)
            or (topic == IMAGE_TOPIC and not images)
        ):
            continue
        if topic == IMAGE_TOPIC and chosen[stamp] in bogus:
            message = store.deserialize_cdr(raw, msgtype)
            message.encoding = 'bogus'
            raw = store.serialize_cdr(message, msgtype)
        kept.append((topic, msgtype, stamp, raw))
    return write_bag(out, kept)
