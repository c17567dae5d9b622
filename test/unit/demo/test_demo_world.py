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

"""Tests for the synthetic route world and the demo / image-folder bag writers."""

from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np
import pytest
from salience_ros.demo.bag import DEMO_SEED, DEMO_START_NS, make_demo_bag
from salience_ros.demo.world import default_conditions, render_route, RouteWorld
from salience_ros.io.bags import jazzy_typestore
from salience_ros.io.image_bags import (
    bag_from_images,
    IMAGE_TOPIC,
    POSE_TOPIC,
    traverse_info as demo_bag_info,
)
from support.paths import REPO_ROOT

# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------


def _patch_normalised(images: np.ndarray, size=(64, 32), patch: int = 8) -> np.ndarray:
    """Greyscale, area-downsample to ``size`` and normalise each patch to zero mean / unit std."""
    w, h = size
    g = np.array(
        [
            cv2.resize(cv2.cvtColor(im, cv2.COLOR_RGB2GRAY), size, interpolation=cv2.INTER_AREA)
            for im in images
        ],
        np.float64,
    )
    p = g.reshape(len(g), h // patch, patch, w // patch, patch)
    m = p.mean(axis=(2, 4), keepdims=True)
    s = p.std(axis=(2, 4), keepdims=True)
    n = np.where(s > 0, (p - m) / np.where(s > 0, s, 1.0), 0.0)
    return n.reshape(len(g), h, w)


def _fraction_correct(ref, qry, rows: slice, tol_m: float = 5.0) -> float:
    """Return the fraction of nearest-neighbour frame matches on ``rows`` within ``tol_m``."""
    a, b = _patch_normalised(ref.images), _patch_normalised(qry.images)
    d = np.abs(a[None, :, rows] - b[:, None, rows]).mean(axis=(2, 3))
    best = d.argmin(axis=1)
    err = np.linalg.norm(ref.xy[best] - qry.xy, axis=1)
    return float((err <= tol_m).mean())


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _read_bag(bag_dir: Path):
    from rosbags.rosbag2 import Reader

    ts = jazzy_typestore()
    out: dict[str, list] = {}
    types = {}
    with Reader(bag_dir) as reader:
        for conn in reader.connections:
            types[conn.topic] = conn.msgtype
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, ts.deserialize_cdr(raw, conn.msgtype)))
    return types, out


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _image_array(msg) -> np.ndarray:
    ch = {'mono8': 1, 'rgb8': 3}[msg.encoding]
    a = np.asarray(msg.data, np.uint8).reshape(msg.height, msg.step)[:, : msg.width * ch]
    return a.reshape(msg.height, msg.width, ch) if ch == 3 else a


# --------------------------------------------------------------------------
# world
# --------------------------------------------------------------------------


def test_render_is_deterministic_and_seed_dependent():
    a = render_route(seed=5, frames=12, width=128, height=64, traverse=1)
    b = render_route(seed=5, frames=12, width=128, height=64, traverse=1)
    c = render_route(seed=6, frames=12, width=128, height=64, traverse=1)
    assert a.images.shape == (12, 64, 128, 3) and a.images.dtype == np.uint8
    assert np.array_equal(a.images, b.images) and np.array_equal(a.xy, b.xy)
    assert not np.array_equal(a.images, c.images)
    # traverse 2 of the same seed is reproducible too, and looks different
    t2a = render_route(seed=5, frames=12, width=128, height=64, traverse=2)
    t2b = render_route(seed=5, frames=12, width=128, height=64, traverse=2)
    assert np.array_equal(t2a.images, t2b.images)
    assert np.abs(t2a.images[0].astype(int) - a.images[0].astype(int)).mean() > 10
    # the world does not depend on the traverse length: a shorter run is a prefix
    short = render_route(seed=5, frames=5, width=128, height=64, traverse=1)
    assert np.array_equal(short.images, a.images[:5]) and np.allclose(short.xy, a.xy[:5])
    # frame access
    f = a[3]
    assert f.image.shape == (64, 128, 3) and (f.x, f.y) == (a.xy[3, 0], a.xy[3, 1])
    assert len(list(a)) == 12


def test_trajectories():
    world = RouteWorld(DEMO_SEED)
    t1 = world.trajectory(300, 1, default_conditions(1))[0]
    t2 = world.trajectory(300, 2, default_conditions(2))[0]
    step1 = np.diff(t1)
    assert np.all(step1 > 1.0) and np.all(step1 < 1.6)  # ~1.3 m per frame
    ratio = np.diff(t2) / world.nominal_speed(t2[:-1])
    assert ratio.min() >= 0.8 - 1e-9 and ratio.max() <= 1.25 + 1e-9
    assert ratio.min() < 0.9 and ratio.max() > 1.1  # really slower and faster stretches
    assert t2[-1] <= t1[-1]  # every traverse-2 frame has a true match in traverse 1
    assert np.abs(t1 - t2).max() > 10.0  # not index aligned
    # a few hundred metres of gently curving road
    xy, h = world.pose_at(t1)
    assert 300 < np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)) < 500
    assert 0.05 < np.ptp(np.unwrap(h)) < 1.5


@pytest.fixture(scope='module')
def demo_traverses():
    world = RouteWorld(DEMO_SEED)
    return tuple(
        render_route(seed=DEMO_SEED, frames=300, width=256, height=128, traverse=t, world=world)
        for t in (1, 2)
    )


@pytest.mark.slow
def test_horizon_band_is_salient(demo_traverses):
    ref, qry = demo_traverses
    top = _fraction_correct(ref, qry, slice(0, 11))
    mid = _fraction_correct(ref, qry, slice(11, 21))
    bot = _fraction_correct(ref, qry, slice(21, 32))
    whole = _fraction_correct(ref, qry, slice(0, 32))
    print(
        f'fraction within 5 m: top {top:.2f} middle {mid:.2f} bottom {bot:.2f} whole {whole:.2f}'
    )
    assert mid >= 0.7
    assert mid >= top + 0.35
    assert mid >= bot + 0.5
    assert bot <= 0.15  # the road looks the same everywhere
    assert 0.3 <= whole <= 0.8  # single frames are imperfect: room for sequence matching


# --------------------------------------------------------------------------
# demo bag
# --------------------------------------------------------------------------


def test_demo_bag_reproducible_and_readable(tmp_path):
    kw = {'seed': 7, 'frames_per_traverse': 15, 'width': 128, 'height': 64, 'rate_hz': 10.0}
    a = make_demo_bag(tmp_path / 'a' / 'demo', **kw)
    b = make_demo_bag(tmp_path / 'b' / 'demo', **kw)
    c = make_demo_bag(tmp_path / 'c' / 'demo', **{**kw, 'seed': 8})
    files_a = sorted(p.name for p in a.iterdir())
    assert files_a == ['demo.mcap', 'metadata.yaml']
    for name in files_a:
        assert _sha256(a / name) == _sha256(b / name), name
    assert _sha256(a / 'demo.mcap') != _sha256(c / 'demo.mcap')
    with pytest.raises(FileExistsError):
        make_demo_bag(a, **kw)
    make_demo_bag(a, overwrite=True, **kw)
    assert _sha256(a / 'demo.mcap') == _sha256(b / 'demo.mcap')

    types, msgs = _read_bag(a)
    assert types == {
        IMAGE_TOPIC: 'sensor_msgs/msg/Image',
        POSE_TOPIC: 'geometry_msgs/msg/PoseStamped',
    }
    imgs, poses = msgs[IMAGE_TOPIC], msgs[POSE_TOPIC]
    assert len(imgs) == 30 and len(poses) == 30
    for (t_img, im), (t_pose, ps) in zip(imgs, poses):
        assert t_img == t_pose == _stamp_ns(im) == _stamp_ns(ps)
        assert (im.height, im.width, im.encoding, im.step) == (64, 128, 'rgb8', 384)
        assert im.header.frame_id == 'camera' and ps.header.frame_id == 'map'
    stamps = np.array([t for t, _ in imgs])
    assert stamps[0] == DEMO_START_NS
    gaps = np.diff(stamps)
    assert np.all(gaps[:14] == 100_000_000) and np.all(gaps[15:] == 100_000_000)
    assert gaps[14] == 2_100_000_000  # 2 s pause between the traverses
    info = demo_bag_info(a)
    assert info['traverse_first_index'] == [0, 15]
    assert info['traverse_start_ns'] == [int(stamps[0]), int(stamps[15])]

    # contents equal the generator's output
    world = RouteWorld(7)
    r1 = render_route(seed=7, frames=15, width=128, height=64, traverse=1, world=world)
    r2 = render_route(seed=7, frames=15, width=128, height=64, traverse=2, world=world)
    want_img = np.concatenate([r1.images, r2.images])
    want_xy = np.concatenate([r1.xy, r2.xy])
    want_h = np.concatenate([r1.heading, r2.heading])
    for k, ((_, im), (_, ps)) in enumerate(zip(imgs, poses)):
        assert np.array_equal(_image_array(im), want_img[k])
        p, q = ps.pose.position, ps.pose.orientation
        assert (p.x, p.y, p.z) == pytest.approx((want_xy[k, 0], want_xy[k, 1], 0.0))
        assert 2 * np.arctan2(q.z, q.w) == pytest.approx(
            np.arctan2(np.sin(want_h[k]), np.cos(want_h[k]))
        )
    # traverse 2 starts again at the route start
    assert np.linalg.norm(want_xy[15] - want_xy[0]) < 2.0


def test_bundled_demo_bag_matches_generator_settings():
    bag = REPO_ROOT / 'bags' / 'demo_route'
    if not (bag / 'metadata.yaml').exists():
        pytest.skip(f'{bag} not generated')
    info = demo_bag_info(bag)
    assert info['traverse_first_index'] == [0, 300]
    assert f'seed={DEMO_SEED}' in info['generator']
    assert (bag / 'demo_route.mcap').stat().st_size < 8_000_000


# --------------------------------------------------------------------------
# image folder -> bag
# --------------------------------------------------------------------------


def test_bag_from_images(tmp_path):
    src = tmp_path / 'imgs'
    src.mkdir()
    rng = np.random.default_rng(0)
    grey = rng.integers(0, 255, (32, 64), dtype=np.uint8)
    colour = rng.integers(0, 255, (32, 64, 3), dtype=np.uint8)  # RGB
    cv2.imwrite(str(src / 'img10.png'), grey)  # natural order: img2 < img10 < img11
    cv2.imwrite(str(src / 'img2.png'), cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR))  # 3 equal channels
    cv2.imwrite(str(src / 'img11.png'), cv2.cvtColor(colour, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(src / 'img12.jpg'), np.full((32, 64), 77, np.uint8))
    (src / 'notes.txt').write_text('not an image')

    out = bag_from_images(src, tmp_path / 'bag', rate_hz=4.0)
    types, msgs = _read_bag(out)
    assert types[IMAGE_TOPIC] == 'sensor_msgs/msg/Image'
    imgs, poses = msgs[IMAGE_TOPIC], msgs[POSE_TOPIC]
    assert [m.encoding for _, m in imgs] == ['mono8', 'mono8', 'rgb8', 'mono8']
    assert np.array_equal(_image_array(imgs[0][1]), grey) and np.array_equal(
        _image_array(imgs[1][1]), grey
    )
    assert np.array_equal(_image_array(imgs[2][1]), colour)
    assert [(m.height, m.width) for _, m in imgs] == [(32, 64)] * 4
    stamps = [t for t, _ in imgs]
    assert stamps == [DEMO_START_NS + i * 250_000_000 for i in range(4)]
    assert [_stamp_ns(m) for _, m in imgs] == stamps
    assert [m.pose.position.x for _, m in poses] == [0.0, 1.0, 2.0, 3.0]
    assert [t for t, _ in poses] == stamps

    csv_path = tmp_path / 'gt.csv'
    csv_path.write_text('index,x,y\n0,1.5,2.5\n1,3.0,4.0\n3,9.0,-1.0\n')
    with pytest.raises(ValueError, match=r'gt.csv: no position for 1 of the 4 frames \(index 2\)'):
        bag_from_images(
            src, tmp_path / 'bag2', ground_truth=csv_path, topic='/cam'
        )  # only the rows it has: refused
    assert not (tmp_path / 'bag2').exists()
    csv_path.write_text('index,x,y\n0,1.5,2.5\n1,3.0,4.0\n2,5.0,0.0\n3,9.0,-1.0\n')
    out2 = bag_from_images(src, tmp_path / 'bag2', ground_truth=csv_path, topic='/cam')
    _, msgs2 = _read_bag(out2)
    assert len(msgs2['/cam']) == 4
    got = [(_stamp_ns(m), m.pose.position.x, m.pose.position.y) for _, m in msgs2[POSE_TOPIC]]
    assert got == [
        (stamps[0], 1.5, 2.5),
        (DEMO_START_NS + 100_000_000, 3.0, 4.0),
        (DEMO_START_NS + 200_000_000, 5.0, 0.0),
        (DEMO_START_NS + 300_000_000, 9.0, -1.0),
    ]


def test_bag_from_nordland_frames(tmp_path, shared_data_dir):
    summer = shared_data_dir('nordland', 'summer')
    out = bag_from_images(summer, tmp_path / 'nordland_summer', limit=50)
    types, msgs = _read_bag(out)
    imgs, poses = msgs[IMAGE_TOPIC], msgs[POSE_TOPIC]
    assert len(imgs) == len(poses) == 50
    assert {(m.height, m.width, m.encoding) for _, m in imgs} == {(32, 64, 'mono8')}
    assert [m.pose.position.x for _, m in poses] == [float(i) for i in range(50)]
    first = cv2.imread(str(sorted(summer.glob('*.png'))[0]), cv2.IMREAD_GRAYSCALE)
    assert np.array_equal(_image_array(imgs[0][1]), first)


def test_a_same_day_second_traverse_keeps_the_light_and_changes_the_rest():
    from salience_ros.demo.world import (
        Conditions,
        DAY_FIELDS,
        default_conditions,
        second_traverse_conditions,
    )

    same, changed = second_traverse_conditions('same-day'), second_traverse_conditions('changed')
    assert changed == default_conditions(2)
    for name in DAY_FIELDS:
        assert getattr(same, name) == getattr(Conditions(), name)
    for name in ('lateral_offset_m', 'speed_ratio', 'oncoming_per_km', 'cloud_drift_px'):
        assert getattr(same, name) == getattr(changed, name) != getattr(Conditions(), name)
    with pytest.raises(ValueError, match='second traverse must be one of changed, same-day'):
        second_traverse_conditions('night')
