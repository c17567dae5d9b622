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
Deterministic synthetic route world for demos and tests.

Over 600 lines on purpose: one seeded world (landmarks, sky, road, camera, conditions) whose
parts draw from one random stream in a fixed order; the bundled bag's bytes depend on it.

A forward-looking pinhole camera drives along a gently curving road.  The
world is built so that the *salience* of image regions matters, as in the
ACRA 2012 paper on region salience for SeqSLAM:

* the **horizon band** (middle third of the image) holds roadside landmarks
  (buildings, poles with signs, trees) whose type, size, colour and spacing
  are drawn from the seed, so every place looks different;
* the **sky** (top third) is bright and washed out; it carries soft clouds
  that are different on every traverse, so it is uninformative or
  misleading;
* the **road** (bottom third) has lane marks that look the same everywhere,
  so it is uninformative.

Traverse 1 is a clear day.  Traverse 2 (and later ones) change the global
light level and gamma, add a colour cast, haze / fog and sensor noise, other
clouds, a slightly different lane position and a different speed profile
(0.8x .. 1.25x of traverse 1 in stretches), so frames of the two traverses
are not index aligned.  Ground truth is the camera position in metres.

Conventions
-----------
World frame: x east, y north (metres), heading in radians counter-clockwise
from the +x axis.  Camera frame: X right, Y down, Z forward.  Images are RGB
``uint8`` arrays of shape ``(height, width, 3)``.

Everything here is pure numpy + OpenCV and bit-for-bit deterministic for a
given seed, traverse and image size.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Iterator, NamedTuple

import cv2
import numpy as np

__all__ = [
    'CAMERA_HEIGHT_M',
    'Conditions',
    'Frame',
    'RouteTraverse',
    'RouteWorld',
    'default_conditions',
    'DAY_FIELDS',
    'render_route',
    'SECOND_TRAVERSES',
    'second_traverse_conditions',
]

#: Camera height above the road (m).
CAMERA_HEIGHT_M = 1.5
#: Horizontal field of view of the camera (degrees).
HFOV_DEG = 60.0
#: Nominal distance travelled per frame on traverse 1 (m); 1.3 m at 10 Hz is 47 km/h.
STEP_M = 1.3

_BLOCK_M = 50.0  # landmarks are generated per block of road, seeded by block index
_ROUTE_RES_M = 0.25  # resolution of the integrated route polyline
_LOOKAHEAD_M = 260.0  # how far ahead the road / landmarks are rendered (m)
_NEAR_M = 0.5  # near clipping plane
_ROAD_HALF_W = 3.6  # half road width (m)
_DASH_PERIOD_M = 10.0  # centre-line dash period (m), same everywhere
_DASH_LEN_M = 3.5
_SHIFT = 4  # cv2 sub-pixel bits
_SCALE = float(1 << _SHIFT)


# --------------------------------------------------------------------------
# public data types
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Conditions:
    """
    Appearance conditions of one traverse.

    Fields:
        gain: global light level multiplier (1 = nominal).
        gamma: display gamma applied to [0, 1] intensities (>1 darkens mid-tones).
        cast: per-channel RGB multipliers (colour cast).
        haze: blend factor [0, 1] of the whole image toward ``haze_rgb``.
        haze_rgb: haze colour (RGB, 0..255).
        fog_visibility_m: distance (m) at which landmark contrast drops to 1/e.
        noise_sigma: std-dev of additive Gaussian sensor noise (grey levels).
            Off by default: it barely changes 64x32 matching but makes images
            incompressible (a 300-frame bag grows from ~3 MB to ~35 MB).
        speckle: fraction of pixels per frame hit by drizzle / hot-pixel
            specks (bright single-pixel dots, new positions every frame).
        cloud_density: number of clouds per radian of azimuth.
        cloud_contrast: peak cloud brightness change (grey levels).
        cloud_drift_px: horizontal cloud drift per frame (pixels at 320 px width).
        lateral_offset_m: camera offset to the right of the road centre (m).
        yaw_wobble_rad: amplitude of a slow steering wobble (rad).
        speed_ratio: (low, high) bounds of the per-stretch speed ratio to
            traverse 1; (1, 1) keeps the traverse-1 speed profile.
        oncoming_per_km: oncoming cars per km of road (traverse specific).
        parked_per_km: cars parked on the shoulders per km (traverse specific).
    """

    gain: float = 1.0
    gamma: float = 1.0
    cast: tuple[float, float, float] = (1.0, 1.0, 1.0)
    haze: float = 0.0
    haze_rgb: tuple[float, float, float] = (235.0, 235.0, 235.0)
    fog_visibility_m: float = 900.0
    noise_sigma: float = 0.0
    speckle: float = 0.0
    cloud_density: float = 5.0
    cloud_contrast: float = 24.0
    cloud_drift_px: float = 0.4
    lateral_offset_m: float = 1.8
    yaw_wobble_rad: float = 0.004
    speed_ratio: tuple[float, float] = (1.0, 1.0)
    oncoming_per_km: float = 10.0
    parked_per_km: float = 12.0


def default_conditions(traverse: int) -> Conditions:
    """
    Conditions used for ``traverse`` (1 = clear reference day, >= 2 = changed).

    Traverse 2 (and later) is a darker, warm-tinted day with haze, fog
    (visibility 60 m), drizzle specks, other clouds and traffic, the camera
    1.2 m further right in the lane, a stronger steering wobble and a speed
    profile of 0.8x .. 1.25x of traverse 1 in stretches.
    """
    if traverse < 1:
        raise ValueError(f'traverse must be >= 1, got {traverse}')
    if traverse == 1:
        return Conditions()
    return Conditions(
        gain=0.72,
        gamma=1.35,
        cast=(1.08, 0.98, 0.82),
        haze=0.22,
        haze_rgb=(225.0, 222.0, 215.0),
        fog_visibility_m=60.0,
        speckle=0.001,
        cloud_density=6.0,
        cloud_contrast=32.0,
        cloud_drift_px=-0.6,
        lateral_offset_m=3.0,
        yaw_wobble_rad=0.008,
        oncoming_per_km=16.0,
        speed_ratio=(0.8, 1.25),
    )


#: The appearance fields of a day (light, colour, haze, fog, drizzle): what a second traverse of
#: the same session keeps from the first.
DAY_FIELDS = ('gain', 'gamma', 'cast', 'haze', 'haze_rgb', 'fog_visibility_m', 'speckle')
#: Second-traverse conditions by name: another day (the bundled bag), or the same day.
SECOND_TRAVERSES = ('changed', 'same-day')


def second_traverse_conditions(kind: str) -> Conditions:
    """
    Return the conditions of a second traverse: ``changed`` or ``same-day``.

    ``same-day``: the route driven again in one session (a loop in map mode): traverse 1's light
    and weather (:data:`DAY_FIELDS`), but other clouds, traffic, lane position, wobble and speed
    profile, as in ``changed``.
    """
    if kind not in SECOND_TRAVERSES:
        raise ValueError(
            f'second traverse must be one of {", ".join(SECOND_TRAVERSES)}, got {kind!r}'
        )
    changed = default_conditions(2)
    if kind == 'changed':
        return changed
    first = Conditions()
    return replace(changed, **{name: getattr(first, name) for name in DAY_FIELDS})


class Frame(NamedTuple):
    """One rendered frame: RGB image and the camera pose (metres, radians)."""

    image: np.ndarray
    x: float
    y: float
    heading: float


@dataclass
class RouteTraverse:
    """
    All frames of one traverse.

    Fields:
        images: ``(N, height, width, 3)`` RGB uint8.
        xy: ``(N, 2)`` camera position in metres (world frame).
        heading: ``(N,)`` camera yaw in radians, CCW from +x.
        s: ``(N,)`` arc length along the route in metres (0 = route start).
        traverse: traverse number (1 = reference).
        seed: world seed.
        conditions: appearance conditions used.
    """

    images: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    s: np.ndarray
    traverse: int
    seed: int
    conditions: Conditions = field(default_factory=Conditions)

    def __len__(self) -> int:
        return int(self.images.shape[0])

    def __getitem__(self, i: int) -> Frame:
        return Frame(
            self.images[i], float(self.xy[i, 0]), float(self.xy[i, 1]), float(self.heading[i])
        )

    def __iter__(self) -> Iterator[Frame]:
        for i in range(len(self)):
            yield self[i]


# --------------------------------------------------------------------------
# world
# --------------------------------------------------------------------------


def _rng(*key: int) -> np.random.Generator:
    return np.random.default_rng([int(k) & 0xFFFFFFFF for k in key])


# random-stream tags
_T_ROUTE, _T_BLOCK, _T_SPEED, _T_CLOUD, _T_NOISE, _T_WOBBLE, _T_CARS = 11, 12, 13, 14, 15, 16, 17


@dataclass
class _Landmark:
    """
    One roadside object.

    ``wverts`` holds the vertices (world x, y, z_up in metres) of all its planar
    world-space polygons; ``wprims`` lists ``(colour, [(start, stop), ...])``
    groups drawn with one fill call each.  ``bills`` are camera-facing
    billboards ``(kind, colour, a, b, lift, dx, pts)`` anchored at ``anchor``:
    kind 1 = rectangle ``a`` x ``b`` m centred ``lift`` m above and ``dx`` m
    right of the anchor, kind 2 = ellipse with semi-axes ``a``, ``b`` centred
    likewise, kind 3 = polygon ``pts`` (k, 2) of (right, up) offsets in metres.
    """

    anchor: np.ndarray
    wverts: np.ndarray
    wprims: list
    bills: list
    size: float  # rough extent (m), used to cull sub-pixel objects


class _Builder:
    """Accumulates the primitives of one landmark."""

    def __init__(self) -> None:
        self.verts: list[np.ndarray] = []
        self.n = 0
        self.wprims: list = []
        self.bills: list = []

    def polys(self, colour: np.ndarray, polys: list[np.ndarray]) -> None:
        ranges = []
        for p in polys:
            self.verts.append(np.asarray(p, np.float64))
            ranges.append((self.n, self.n + len(p)))
            self.n += len(p)
        if ranges:
            self.wprims.append((np.asarray(colour, np.float64), ranges))

    def bill(
        self,
        kind: int,
        colour: np.ndarray,
        a: float = 0.0,
        b: float = 0.0,
        lift: float = 0.0,
        dx: float = 0.0,
        pts=None,
    ) -> None:
        self.bills.append(
            (
                kind,
                np.asarray(colour, np.float64),
                float(a),
                float(b),
                float(lift),
                float(dx),
                None if pts is None else np.asarray(pts, np.float64),
            )
        )

    def done(self, anchor: np.ndarray, size: float) -> _Landmark:
        wv = np.concatenate(self.verts) if self.verts else np.zeros((0, 3))
        return _Landmark(np.asarray(anchor, np.float64), wv, self.wprims, self.bills, float(size))


def _vquad(p0: np.ndarray, p1: np.ndarray, z0: float, z1: float) -> np.ndarray:
    """Vertical quad between ground points p0, p1 (2,) from height z0 to z1."""
    return np.array(
        [[p0[0], p0[1], z0], [p1[0], p1[1], z0], [p1[0], p1[1], z1], [p0[0], p0[1], z1]]
    )


class _WorldContent:
    """Landmark generators (mixed into RouteWorld)."""

    seed: int

    @staticmethod
    def _colour(r: np.random.Generator, lo: float, hi: float, tint=(1.0, 1.0, 1.0)) -> np.ndarray:
        """Random RGB colour with luminance roughly in [lo, hi]."""
        lum = r.uniform(lo, hi)
        c = r.uniform(0.7, 1.3, 3) * np.asarray(tint)
        c = lum * c / (c @ np.array([0.299, 0.587, 0.114]))
        return np.clip(c, 0, 255)

    def _frame_at(self, s: float, lateral: float):
        raise NotImplementedError

    def _block(self, b: int) -> list[_Landmark]:
        cache = self.__dict__.setdefault('_blocks', {})
        if b in cache:
            return cache[b]
        r = _rng(self.seed, _T_BLOCK, b)
        out: list[_Landmark] = []
        lo, hi = b * _BLOCK_M, (b + 1) * _BLOCK_M
        for side in (-1.0, 1.0):  # -1 = left, +1 = right of the road
            for s in np.sort(r.uniform(lo, hi, r.poisson(2.6))):
                out.append(self._near(r, float(s), side))
            for s in np.sort(r.uniform(lo, hi, r.poisson(1.6))):
                out.append(self._mid(r, float(s), side))
            for s in np.sort(r.uniform(lo, hi, r.poisson(0.7))):
                out.append(self._far(r, float(s), side))
        cache[b] = out
        return out

    # near the road: low objects (bushes, fences, walls, signs)
    def _near(self, r: np.random.Generator, s: float, side: float) -> _Landmark:
        lat = side * r.uniform(5.0, 9.0)
        base, t, right = self._frame_at(s, lat)
        bld = _Builder()
        kind = r.choice(4, p=[0.35, 0.2, 0.3, 0.15])
        size = 2.0
        if kind == 0:  # bush
            rx, ry = r.uniform(0.6, 1.8), r.uniform(0.5, 1.3)
            bld.bill(2, self._colour(r, 30, 110, (0.8, 1.2, 0.7)), rx, ry, 0.8 * ry)
            size = 2 * rx
        elif kind in (1, 3):  # fence (rails) or low wall
            length = r.uniform(5.0, 22.0)
            a, e = base - 0.5 * length * t, base + 0.5 * length * t
            col = (
                self._colour(r, 50, 230)
                if kind == 1
                else self._colour(r, 60, 170, (1.1, 1.0, 0.9))
            )
            if kind == 1:
                h = r.uniform(0.9, 1.5)
                bld.polys(col, [_vquad(a, e, 0.75 * h, h), _vquad(a, e, 0.3 * h, 0.45 * h)])
                n_post = max(2, int(length / 2.5))
                posts = [
                    _vquad(
                        a + (k / (n_post - 1) * length - 0.08) * t,
                        a + (k / (n_post - 1) * length + 0.08) * t,
                        0,
                        h,
                    )
                    for k in range(n_post)
                ]
                bld.polys(col * 0.8, posts)
            else:
                h = r.uniform(0.5, 1.3)
                bld.polys(col, [_vquad(a, e, 0.0, h)])
                bld.polys(col * 0.7, [_vquad(a, e, h, h + 0.12)])
            size = length
        else:  # sign on a post
            ph = r.uniform(1.6, 2.8)
            bld.bill(1, self._colour(r, 60, 200), 0.1, ph, 0.5 * ph)
            shape = r.integers(0, 3)
            col = self._colour(r, 15, 245)
            sw = r.uniform(0.6, 1.6)
            if shape == 0:
                bld.bill(1, col, sw, r.uniform(0.5, 1.0), ph)
            elif shape == 1:
                bld.bill(2, col, 0.45 * sw, 0.45 * sw, ph)
            else:
                bld.bill(
                    3,
                    col,
                    pts=[
                        [-0.5 * sw, ph - 0.4 * sw],
                        [0.5 * sw, ph - 0.4 * sw],
                        [0.0, ph + 0.5 * sw],
                    ],
                )
            size = sw
        return bld.done(np.array([*base, 0.0]), size)

    def _house(self, r, bld: _Builder, base, t, right, side, length, height, depth, wall) -> None:
        a, e = base - 0.5 * length * t, base + 0.5 * length * t
        back = side * depth * right
        bld.polys(wall * r.uniform(0.55, 0.8), [_vquad(a, a + back, 0.0, height)])
        bld.polys(wall, [_vquad(a, e, 0.0, height)])
        roof = r.integers(0, 3)
        rcol = self._colour(r, 25, 130, (1.2, 0.9, 0.8))
        if roof == 1:  # gable
            m = 0.5 * (a + e)
            bld.polys(
                rcol, [np.array([[*a, height], [*e, height], [*m, height + r.uniform(1.2, 3.5)]])]
            )
        elif roof == 2:  # pitched roof seen from the front
            rh = r.uniform(1.0, 3.0)
            bld.polys(
                rcol,
                [
                    np.array(
                        [
                            [*a, height],
                            [*e, height],
                            [*(e + 0.4 * back), height + rh],
                            [*(a + 0.4 * back), height + rh],
                        ]
                    )
                ],
            )
        n_fl = max(1, int(height // 3.0))
        n_col = max(1, int(length // r.uniform(2.4, 4.0)))
        wcol = (
            self._colour(r, 10, 80)
            if r.random() < 0.7
            else self._colour(r, 170, 250, (1.1, 1.0, 0.8))
        )
        ww, wh = r.uniform(0.6, 1.3), r.uniform(0.7, 1.4)
        wins = []
        for i in range(n_fl):
            z0 = 1.0 + i * (height - 1.0) / n_fl
            if z0 + wh > height - 0.2:
                break
            for j in range(n_col):
                c = (j + 0.5) / n_col * length - 0.5 * length
                wins.append(
                    _vquad(base + (c - 0.5 * ww) * t, base + (c + 0.5 * ww) * t, z0, z0 + wh)
                )
        bld.polys(wcol, wins)

    def _tree(self, r, bld: _Builder, height: float, dx: float = 0.0) -> None:
        trunk_h = r.uniform(0.15, 0.4) * height
        bld.bill(
            3,
            self._colour(r, 25, 70),
            pts=[
                [dx - 0.2, 0],
                [dx + 0.2, 0],
                [dx + 0.2, trunk_h + 0.3],
                [dx - 0.2, trunk_h + 0.3],
            ],
        )
        col = self._colour(r, 30, 130, (0.75, 1.25, 0.7))
        crown = height - trunk_h
        if r.random() < 0.5:  # round crown
            ry = 0.5 * crown
            bld.bill(2, col, ry * r.uniform(0.6, 1.2), ry, trunk_h + ry, dx)
        else:  # conifer
            tiers = int(r.integers(1, 4))
            w = crown * r.uniform(0.2, 0.4)
            for k in range(tiers):
                z0 = trunk_h + k * crown / (tiers + 1)
                wk = w * (1 - k / (tiers + 1))
                bld.bill(
                    3,
                    col * (1 + 0.07 * k),
                    pts=[[dx - wk, z0], [dx + wk, z0], [dx, z0 + 2 * crown / (tiers + 1)]],
                )

    # mid distance: houses, barns, trees
    def _mid(self, r: np.random.Generator, s: float, side: float) -> _Landmark:
        lat = side * r.uniform(11.0, 35.0)
        base, t, right = self._frame_at(s, lat)
        bld = _Builder()
        kind = r.choice(3, p=[0.45, 0.15, 0.4])
        if kind == 0:
            length, height = r.uniform(6.0, 14.0), r.uniform(3.0, 6.5)
            self._house(
                r,
                bld,
                base,
                t,
                right,
                side,
                length,
                height,
                r.uniform(5, 10),
                self._colour(r, 40, 225),
            )
            size = length
        elif kind == 1:  # barn / shed in a strong colour
            length, height = r.uniform(8.0, 18.0), r.uniform(3.0, 6.0)
            self._house(
                r,
                bld,
                base,
                t,
                right,
                side,
                length,
                height,
                r.uniform(6, 12),
                self._colour(
                    r,
                    40,
                    160,
                    tuple(r.choice([[1.5, 0.6, 0.5], [0.6, 0.8, 1.4], [1.2, 1.2, 0.5]])),
                ),
            )
            size = length
        else:
            height = r.uniform(3.0, 8.0)
            self._tree(r, bld, height)
            size = 0.5 * height
        return bld.done(np.array([*base, 0.0]), size)

    # far from the road: big buildings, tree lines, rare towers
    def _far(self, r: np.random.Generator, s: float, side: float) -> _Landmark:
        lat = side * r.uniform(40.0, 90.0)
        base, t, right = self._frame_at(s, lat)
        bld = _Builder()
        kind = r.choice(3, p=[0.45, 0.45, 0.1])
        if kind == 0:
            length, height = r.uniform(15.0, 40.0), r.uniform(6.0, 16.0)
            self._house(
                r,
                bld,
                base,
                t,
                right,
                side,
                length,
                height,
                r.uniform(10, 20),
                self._colour(r, 40, 210),
            )
            size = length
        elif kind == 1:  # tree line: several trees around the anchor
            n = int(r.integers(4, 10))
            for dx in np.sort(r.uniform(-15.0, 15.0, n)):
                self._tree(r, bld, r.uniform(6.0, 12.0), float(dx))
            size = 30.0
        else:  # silo / tower
            w, h = r.uniform(3.0, 6.0), r.uniform(10.0, 20.0)
            col = self._colour(r, 60, 200)
            bld.bill(1, col, w, h, 0.5 * h)
            bld.bill(2, col * 0.8, 0.5 * w, 0.25 * w, h)
            size = w
        return bld.done(np.array([*base, 0.0]), size)


class RouteWorld(_WorldContent):
    """
    A seeded, effectively infinite route with roadside landmarks.

    The road geometry and landmark layout depend only on ``seed`` (landmarks are
    generated per 50 m block of road), so any number of traverses of any length
    see exactly the same world.
    """

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)
        r = _rng(self.seed, _T_ROUTE)
        self._heading0 = float(r.uniform(-np.pi, np.pi))
        self._curve_amp = r.uniform(0.08, 0.2, 3)
        self._curve_per = r.uniform(300.0, 800.0, 3)
        self._curve_phase = r.uniform(0.0, 2 * np.pi, 3)
        self._speed_amp = float(r.uniform(0.06, 0.14))
        self._speed_per = float(r.uniform(120.0, 260.0))
        self._speed_phase = float(r.uniform(0.0, 2 * np.pi))
        self._s_grid = np.zeros(1)
        self._xy_grid = np.zeros((1, 2))
        self._blocks: dict[int, list[_Landmark]] = {}

    # ---- route geometry --------------------------------------------------

    def heading_at(self, s: np.ndarray | float) -> np.ndarray:
        """Road heading (rad, CCW from +x) at arc length ``s`` (m)."""
        s = np.asarray(s, dtype=np.float64)
        h = np.full(s.shape, self._heading0)
        for a, p, ph in zip(self._curve_amp, self._curve_per, self._curve_phase):
            h = h + a * (np.sin(2 * np.pi * s / p + ph) - np.sin(ph))
        return h

    def _ensure_route(self, s_max: float) -> None:
        if self._s_grid[-1] >= s_max:
            return
        n = int(np.ceil(s_max / _ROUTE_RES_M / 4096.0)) * 4096 + 1
        s = np.arange(n, dtype=np.float64) * _ROUTE_RES_M
        mid = self.heading_at(s[:-1] + 0.5 * _ROUTE_RES_M)
        d = np.stack([np.cos(mid), np.sin(mid)], axis=1) * _ROUTE_RES_M
        xy = np.zeros((n, 2))
        xy[1:] = np.cumsum(d, axis=0)  # sequential sum: the prefix is identical for any length
        self._s_grid, self._xy_grid = s, xy

    def road_point(self, s: np.ndarray | float) -> np.ndarray:
        """Road-centre position(s) ``(..., 2)`` in metres at arc length ``s`` (m, >= 0)."""
        s = np.asarray(s, dtype=np.float64)
        if s.size:
            self._ensure_route(float(np.max(s)) + 1.0)
        x = np.interp(s, self._s_grid, self._xy_grid[:, 0], left=np.nan)
        y = np.interp(s, self._s_grid, self._xy_grid[:, 1], left=np.nan)
        out = np.stack([x, y], axis=-1)
        neg = s < 0  # before the route start: extend straight backwards
        if np.any(neg):
            h0 = self._heading0
            back = np.stack([np.cos(h0) * s, np.sin(h0) * s], axis=-1)
            out = np.where(neg[..., None], back, out)
        return out

    def pose_at(
        self, s: np.ndarray | float, lateral_m: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the position ``lateral_m`` to the right of the road centre, and the road heading.

        Position ``(..., 2)`` (m), heading (rad).
        """
        p = self.road_point(s)
        h = self.heading_at(s)
        right = np.stack([np.sin(h), -np.cos(h)], axis=-1)
        return p + lateral_m * right, h

    def _frame_at(self, s: float, lateral: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p = self.road_point(s)
        h = float(self.heading_at(s))
        t = np.array([np.cos(h), np.sin(h)])
        right = np.array([np.sin(h), -np.cos(h)])
        return p + lateral * right, t, right

    def nominal_speed(self, s: np.ndarray | float) -> np.ndarray:
        """Traverse-1 distance per frame (m) as a function of arc length (m)."""
        s = np.asarray(s, dtype=np.float64)
        return STEP_M * (
            1.0 + self._speed_amp * np.sin(2 * np.pi * s / self._speed_per + self._speed_phase)
        )

    def landmarks_between(self, s0: float, s1: float) -> list[_Landmark]:
        """All landmarks generated for the road blocks overlapping arc lengths [s0, s1] (m)."""
        b0 = int(np.floor(s0 / _BLOCK_M)) - 1
        b1 = int(np.floor(s1 / _BLOCK_M)) + 1
        out: list[_Landmark] = []
        for b in range(max(b0, -2), b1 + 1):
            out.extend(self._block(b))
        return out

    # ---- traverses -------------------------------------------------------

    def trajectory(
        self, frames: int, traverse: int, conditions: Conditions
    ) -> tuple[np.ndarray, np.ndarray]:
        """Arc length (m) and steering wobble (rad) of each frame of a traverse."""
        ref = np.zeros(frames)
        for k in range(1, frames):
            ref[k] = ref[k - 1] + float(self.nominal_speed(ref[k - 1]))
        lo, hi = conditions.speed_ratio
        s = ref
        if traverse != 1 and frames > 1 and not (lo == 1.0 and hi == 1.0):
            r = _rng(self.seed, _T_SPEED, traverse)
            ratio = np.empty(frames)
            k = 0
            fast = bool(r.random() < 0.5)
            while k < frames:  # alternating slower / faster stretches
                n = int(r.integers(25, 80))
                ratio[k:k + n] = (
                    r.uniform(min(1.08, hi), hi) if fast else r.uniform(lo, max(0.93, lo))
                )
                fast = not fast
                k += n
            ratio = np.convolve(np.pad(ratio, 4, mode='edge'), np.ones(9) / 9.0, mode='valid')
            target = 0.985 * ref[-1]
            for _ in range(8):  # rescale so that it covers (almost) the same stretch of road
                s = np.zeros(frames)
                for k in range(1, frames):
                    s[k] = s[k - 1] + float(self.nominal_speed(s[k - 1])) * ratio[k - 1]
                ratio = np.clip(ratio * target / s[-1], lo, hi)
        w = _rng(self.seed, _T_WOBBLE, traverse)
        per, ph = w.uniform(60.0, 140.0), w.uniform(0, 2 * np.pi)
        wobble = conditions.yaw_wobble_rad * np.sin(2 * np.pi * np.arange(frames) / per + ph)
        return s, wobble

    def render(
        self,
        *,
        frames: int,
        traverse: int,
        width: int = 320,
        height: int = 160,
        conditions: Conditions | None = None,
    ) -> RouteTraverse:
        """Render ``frames`` frames of ``traverse``; see :func:`render_route`."""
        if frames < 1:
            raise ValueError('frames must be >= 1')
        if width < 16 or height < 8:
            raise ValueError('image too small')
        cond = conditions if conditions is not None else default_conditions(traverse)
        s, wobble = self.trajectory(frames, traverse, cond)
        self._ensure_route(float(s[-1]) + _LOOKAHEAD_M + 2 * _BLOCK_M)
        xy, road_h = self.pose_at(s, cond.lateral_offset_m)
        yaw = road_h + wobble
        renderer = _Renderer(
            self, width, height, cond, traverse, float(s[-1]) + _LOOKAHEAD_M + 1.8 * frames + 100.0
        )
        images = np.empty((frames, height, width, 3), np.uint8)
        for k in range(frames):
            images[k] = renderer.frame(k, float(s[k]), xy[k], float(yaw[k]))
        return RouteTraverse(images, xy, yaw, s, traverse, self.seed, cond)


# --------------------------------------------------------------------------
# renderer
# --------------------------------------------------------------------------


def _clip_near(cam: np.ndarray, near: float) -> np.ndarray:
    """Clip a convex polygon ``(k, 3)`` in camera coordinates against ``Z >= near``."""
    out = []
    k = len(cam)
    for i in range(k):
        a, b = cam[i], cam[(i + 1) % k]
        ina, inb = a[2] >= near, b[2] >= near
        if ina:
            out.append(a)
        if ina != inb:
            out.append(a + (near - a[2]) / (b[2] - a[2]) * (b - a))
    return np.array(out) if out else np.zeros((0, 3))


class _Renderer:
    """Draws frames of one traverse (fixed image size and conditions)."""

    def __init__(
        self,
        world: RouteWorld,
        width: int,
        height: int,
        cond: Conditions,
        traverse: int,
        car_span: float,
    ) -> None:
        self.w, self.h = width, height
        self.world = world
        self.cond = cond
        self.traverse = traverse
        self.f = 0.5 * width / np.tan(np.radians(HFOV_DEG) / 2)
        self.cx = 0.5 * width
        self.cy = 0.5 * height
        self.tan_half = 0.5 * width / self.f
        self.noise_rng = _rng(world.seed, _T_NOISE, traverse, width, height)
        self.fog_rgb = np.array([232.0, 234.0, 236.0])
        self._make_sky_panorama()
        self._make_ground()
        self._make_lut()
        self._make_cars(car_span)

    # ---- static layers ----------------------------------------------------

    def _make_sky_panorama(self) -> None:
        """Cylindrical 360 deg sky panorama with traverse-specific soft clouds."""
        c = self.cond
        pw = int(np.ceil(2 * np.pi * self.f))
        ph = int(np.ceil(self.cy)) + 1
        rows = (np.arange(ph, dtype=np.float32) / max(ph - 1, 1))[:, None, None]
        top = np.array([228.0, 233.0, 243.0], np.float32)  # washed out, almost white
        hor = np.array([246.0, 247.0, 248.0], np.float32)
        sky = np.repeat(top * (1 - rows) + hor * rows, pw, axis=1)
        cloud = np.zeros((ph, pw), np.float32)
        r = _rng(self.world.seed, _T_CLOUD, self.traverse)
        sx = self.w / 320.0
        for _ in range(int(round(c.cloud_density * 2 * np.pi))):
            u, v = r.uniform(0, pw), r.uniform(0.05, 0.9) * ph
            ax = r.uniform(12, 45) * sx
            ay = ax * r.uniform(0.25, 0.6)
            amp = r.uniform(0.4, 1.0) * (1.0 if r.random() < 0.6 else -1.0)
            for du in (-pw, 0, pw):  # wrap around
                cv2.ellipse(
                    cloud,
                    (int((u + du) * _SCALE), int(v * _SCALE)),
                    (int(ax * _SCALE), int(ay * _SCALE)),
                    0,
                    0,
                    360,
                    amp,
                    -1,
                    cv2.LINE_AA,
                    _SHIFT,
                )
        cloud = cv2.GaussianBlur(cloud, (0, 0), sigmaX=max(1.0, 6.0 * sx))
        cloud = np.clip(cloud, -1.5, 1.5) * c.cloud_contrast
        self.sky_pano = np.clip(
            sky - cloud[..., None] * np.array([1.0, 1.0, 0.6], np.float32), 0, 255
        )
        self.pano_w = pw

    def _make_ground(self) -> None:
        rows = np.arange(self.h, dtype=np.float64) + 0.5
        dv = np.maximum(rows - self.cy, 0.25)
        z = self.f * CAMERA_HEIGHT_M / dv  # distance of the ground seen in each row
        self.row_fog = (1.0 - np.exp(-z / self.cond.fog_visibility_m)).astype(np.float32)
        self.grass = (96.0, 118.0, 70.0)

    def _make_lut(self) -> None:
        """Per-channel lookup table for light level, gamma, colour cast and haze."""
        c = self.cond
        x = np.arange(256, dtype=np.float64) / 255.0
        lut = np.empty((256, 3), np.float64)
        for ch in range(3):
            y = np.power(x, c.gamma) * c.gain * c.cast[ch] * 255.0
            lut[:, ch] = y * (1.0 - c.haze) + c.haze_rgb[ch] * c.haze
        self.lut = lut.astype(np.float32)
        self.lut_u8 = np.clip(np.rint(lut), 0, 255).astype(np.uint8)

    def _make_cars(self, span: float) -> None:
        """
        Traverse-specific traffic: oncoming cars (lane left of centre) and parked cars.

        Cars are generated per 50 m block of their frame-0 position, seeded by
        block, so a shorter traverse sees exactly the cars of a longer one.
        """
        c = self.cond
        s0, speed, lat, wid, hgt, col = [], [], [], [], [], []
        for blk in range(int(np.ceil(span / _BLOCK_M)) + 1):
            r = _rng(self.world.seed, _T_CARS, self.traverse, blk)
            n_on = int(r.poisson(c.oncoming_per_km * _BLOCK_M / 1000.0))
            n_pk = int(r.poisson(c.parked_per_km * _BLOCK_M / 1000.0))
            s0 += list(r.uniform(blk * _BLOCK_M, (blk + 1) * _BLOCK_M, n_on + n_pk))
            speed += (
                list(r.uniform(1.0, 1.7, n_on)) + [0.0] * n_pk
            )  # m per frame, toward the camera
            lat += [-1.8] * n_on + list(r.choice([-5.4, 5.4], n_pk))
            w = r.uniform(1.7, 2.5, n_on + n_pk)
            wid += list(w)
            hgt += list(w * r.uniform(0.65, 1.4, n_on + n_pk))
            col += [self.world._colour(r, 25, 235) for _ in range(n_on + n_pk)]
        self.cars = (
            np.array(s0),
            np.array(speed),
            np.array(lat),
            np.array(wid),
            np.array(hgt),
            col,
        )

    def _cars_at(self, k: int, s: float) -> list[_Landmark]:
        s0, speed, lat, wid, hgt, col = self.cars
        sc = s0 - speed * k
        out = []
        for i in np.flatnonzero((sc > s - 20.0) & (sc < s + _LOOKAHEAD_M)):
            base, _, _ = self.world._frame_at(float(sc[i]), float(lat[i]))
            b = _Builder()
            w, h = float(wid[i]), float(hgt[i])
            b.bill(1, col[i], w, 0.55 * h, 0.2 * h + 0.275 * h)  # body
            b.bill(1, col[i] * 0.35, 0.8 * w, 0.3 * h, 0.9 * h - 0.15 * h)  # windows
            b.bill(1, (20.0, 20.0, 20.0), 0.9 * w, 0.2 * h, 0.1 * h)  # wheels / shadow
            out.append(b.done(np.array([*base, 0.0]), w))
        return out

    # ---- helpers ----------------------------------------------------------

    def _fogged(self, col: np.ndarray, z: float) -> tuple[float, float, float]:
        a = 1.0 - np.exp(-max(z, 0.0) / self.cond.fog_visibility_m)
        c = col * (1 - a) + self.fog_rgb * a
        return (float(c[0]), float(c[1]), float(c[2]))

    def _fill(self, img: np.ndarray, polys: list[np.ndarray], colour) -> None:
        lim = 8.0 * max(self.w, self.h)
        pts = [
            np.round(np.clip(p, -lim, lim) * _SCALE).astype(np.int32) for p in polys if len(p) >= 3
        ]
        if pts:
            cv2.fillPoly(img, pts, colour, cv2.LINE_AA, _SHIFT)

    # ---- one frame --------------------------------------------------------

    def frame(self, k: int, s: float, cam_xy: np.ndarray, yaw: float) -> np.ndarray:
        w, h, f, cx, cy = self.w, self.h, self.f, self.cx, self.cy
        fwd = np.array([np.cos(yaw), np.sin(yaw)])
        rgt = np.array([np.sin(yaw), -np.cos(yaw)])

        def to_cam(p: np.ndarray) -> np.ndarray:
            """World (..., 3) [x, y, z_up] -> camera (..., 3) [X right, Y down, Z forward]."""
            d = p[..., :2] - cam_xy
            return np.stack([d @ rgt, CAMERA_HEIGHT_M - p[..., 2], d @ fwd], axis=-1)

        def project(c: np.ndarray) -> np.ndarray:
            return np.stack(
                [cx + f * c[..., 0] / c[..., 2], cy + f * c[..., 1] / c[..., 2]], axis=-1
            )

        # 1. sky above the horizon (slice of the panorama), grass below
        img = np.empty((h, w, 3), np.uint8)
        n_sky = int(np.ceil(cy))
        u0 = -yaw * f + self.cond.cloud_drift_px * (w / 320.0) * k
        cols = (int(np.floor(u0)) + np.arange(w)) % self.pano_w
        img[:n_sky] = np.rint(self.sky_pano[:n_sky][:, cols]).astype(np.uint8)
        img[n_sky:] = np.array(self.grass, np.uint8)

        # 2. road surface and markings (unfogged; ground fog is applied per row below)
        ss = s + np.concatenate([np.linspace(1.0, 30.0, 30), np.geomspace(32.0, _LOOKAHEAD_M, 36)])
        rh = self.world.heading_at(ss)
        centre = self.world.road_point(ss)
        nrm = np.stack([np.sin(rh), -np.cos(rh)], axis=1)
        zero = np.zeros((len(ss), 1))

        def band(o0: float, o1: float) -> np.ndarray:
            left = project(to_cam(np.concatenate([centre + o0 * nrm, zero], axis=1)))
            right = project(to_cam(np.concatenate([centre + o1 * nrm, zero], axis=1)))
            return np.concatenate([left, right[::-1]])

        self._fill(img, [band(-_ROAD_HALF_W - 1.2, _ROAD_HALF_W + 1.2)], (150, 140, 120))
        self._fill(img, [band(-_ROAD_HALF_W, _ROAD_HALF_W)], (92, 92, 96))
        self._fill(
            img,
            [
                band(-_ROAD_HALF_W + 0.1, -_ROAD_HALF_W + 0.3),
                band(_ROAD_HALF_W - 0.3, _ROAD_HALF_W - 0.1),
            ],
            (232, 232, 228),
        )
        # centre dashes: identical everywhere along the route
        d0 = np.floor(s / _DASH_PERIOD_M) * _DASH_PERIOD_M
        a = d0 + _DASH_PERIOD_M * np.arange(int(150.0 / _DASH_PERIOD_M) + 2)
        a = a[a + _DASH_LEN_M > s + 1.0]
        sd = np.stack([np.maximum(a, s + 1.0), a + _DASH_LEN_M], axis=1).ravel()
        hh = self.world.heading_at(sd)
        cc = self.world.road_point(sd)
        nn = 0.08 * np.stack([np.sin(hh), -np.cos(hh)], axis=1)
        p_l = (cc - nn).reshape(-1, 2, 2)
        p_r = (cc + nn).reshape(-1, 2, 2)
        quads = np.stack([p_l[:, 0], p_r[:, 0], p_r[:, 1], p_l[:, 1]], axis=1)
        quads = np.concatenate([quads, np.zeros(quads.shape[:2] + (1,))], axis=2)
        self._fill(img, list(project(to_cam(quads))), (232, 232, 228))

        # 3. ground fog: a flat ground's distance depends on the image row only
        if self.cond.fog_visibility_m < 1e6:
            g = img[n_sky:].astype(np.float32)
            a_r = self.row_fog[n_sky:, None, None]
            img[n_sky:] = np.rint(g * (1 - a_r) + self.fog_rgb.astype(np.float32) * a_r).astype(
                np.uint8
            )

        # 4. landmarks, far to near (painter's algorithm)
        lms = self.world.landmarks_between(s - 60.0, s + _LOOKAHEAD_M) + self._cars_at(k, s)
        ac = to_cam(np.array([lm.anchor for lm in lms]))
        for i in np.argsort(-ac[:, 2], kind='stable'):
            lm = lms[i]
            x, z = ac[i, 0], ac[i, 2]
            if z > _LOOKAHEAD_M or z < -60.0 or (z > 1.0 and f * lm.size / z < 0.3):
                continue
            if z > 1.0 and abs(x) - lm.size > self.tan_half * z + 2.0:
                continue
            col_z = max(z, 1.0)
            if len(lm.wverts):
                cam = to_cam(lm.wverts)
                if cam[:, 2].max() > _NEAR_M:
                    clip = cam[:, 2].min() < _NEAR_M
                    uv = None if clip else project(cam)
                    for colour, ranges in lm.wprims:
                        if clip:
                            polys = [
                                project(q)
                                for q in (_clip_near(cam[a0:a1], _NEAR_M) for a0, a1 in ranges)
                                if len(q) >= 3
                            ]
                        else:
                            polys = [uv[a0:a1] for a0, a1 in ranges]
                        self._fill(img, polys, self._fogged(colour, col_z))
            if z < 1.5:
                continue
            sc = f / z
            u = cx + f * x / z
            vb = cy + f * CAMERA_HEIGHT_M / z  # image row of the anchor (ground)
            for kind, colour, ba, bb, lift, dx, pts in lm.bills:
                col = self._fogged(colour, z)
                if kind == 1:
                    uc, vc = u + sc * dx, vb - sc * lift
                    hw, hh2 = 0.5 * sc * ba, 0.5 * sc * bb
                    self._fill(
                        img,
                        [
                            np.array(
                                [
                                    [uc - hw, vc - hh2],
                                    [uc + hw, vc - hh2],
                                    [uc + hw, vc + hh2],
                                    [uc - hw, vc + hh2],
                                ]
                            )
                        ],
                        col,
                    )
                elif kind == 2:
                    axes = (
                        max(1, int(round(sc * ba * _SCALE))),
                        max(1, int(round(sc * bb * _SCALE))),
                    )
                    if max(axes) < 16 * max(w, h) * _SCALE:
                        ctr = (
                            int(round((u + sc * dx) * _SCALE)),
                            int(round((vb - sc * lift) * _SCALE)),
                        )
                        cv2.ellipse(img, ctr, axes, 0, 0, 360, col, -1, cv2.LINE_AA, _SHIFT)
                else:
                    self._fill(
                        img, [np.stack([u + sc * pts[:, 0], vb - sc * pts[:, 1]], axis=1)], col
                    )

        return self._post(img)

    def _post(self, img: np.ndarray) -> np.ndarray:
        """Light level, gamma, colour cast and haze (one LUT per channel), then sensor noise."""
        out = np.empty_like(img)
        for ch in range(3):
            out[..., ch] = self.lut_u8[img[..., ch], ch]
        if self.cond.speckle > 0.0:
            n = int(self.noise_rng.binomial(self.w * self.h, self.cond.speckle))
            idx = self.noise_rng.integers(0, self.w * self.h, n)
            flat = out.reshape(-1, 3)
            flat[idx] = np.minimum(flat[idx].astype(np.int16) + 70, 255).astype(np.uint8)
        sigma = self.cond.noise_sigma
        if sigma > 0.0:
            noise = self.noise_rng.standard_normal(img.shape, dtype=np.float32) * np.float32(sigma)
            out = np.clip(np.rint(out.astype(np.float32) + noise), 0, 255).astype(np.uint8)
        return out


# --------------------------------------------------------------------------
# functional API
# --------------------------------------------------------------------------


def render_route(
    *,
    seed: int,
    frames: int,
    width: int = 320,
    height: int = 160,
    traverse: int,
    conditions: Conditions | None = None,
    world: RouteWorld | None = None,
) -> RouteTraverse:
    """
    Render one traverse of the seeded route.

    :param seed: world seed; fixes road geometry, landmarks, clouds, speed profile
        and noise (everything is deterministic given the arguments).
    :param frames: number of frames to render.  Traverse 1 moves about
        ``STEP_M`` = 1.3 m per frame (47 km/h at 10 Hz, +-6..14 % smooth
        variation); later traverses move 0.8x..1.25x of that in stretches
        and cover ~98.5 % of the same distance, so every traverse-2 frame
        has a true match in traverse 1 of the same length.
    :param width, height: image size in pixels (the camera has a 60 deg
        horizontal field of view and a level horizon at mid-height).
    :param traverse: 1 = clear reference day, >= 2 = changed conditions
        (see :func:`default_conditions`).
    :param conditions: override the appearance conditions.
    :param world: reuse an existing :class:`RouteWorld` (must have the same seed).

    Returns a :class:`RouteTraverse` with ``images`` (N, height, width, 3)
    RGB uint8, ``xy`` (N, 2) camera positions in metres, ``heading`` (N,) yaw
    in radians and ``s`` (N,) arc length in metres.  Iterating it yields
    :class:`Frame` tuples ``(image, x, y, heading)``.
    """
    if world is None:
        world = RouteWorld(seed)
    elif world.seed != int(seed):
        raise ValueError('world was built with a different seed')
    return world.render(
        frames=frames, traverse=traverse, width=width, height=height, conditions=conditions
    )


def with_conditions(base: Conditions, **changes) -> Conditions:
    """Copy of ``base`` with some fields changed (convenience for experiments)."""
    return replace(base, **changes)
