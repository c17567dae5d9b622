// Copyright 2026 The salience_ros authors
//
// Licensed under the Apache License, Version 2.0 (the "License");
// you may not use this file except in compliance with the License.
// You may obtain a copy of the License at
//
//     http://www.apache.org/licenses/LICENSE-2.0
//
// Unless required by applicable law or agreed to in writing, software
// distributed under the License is distributed on an "AS IS" BASIS,
// WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
// See the License for the specific language governing permissions and
// limitations under the License.

/* Fused SeqSLAM kernels, loaded with ctypes by salience_ros.core.seqslam._binding. Each computes
 * what its numpy twin in scoring.py (or backends.NumpyBackend, for the region SAD) computes;
 * test/unit/core/test_kernels.py keeps them identical.
 * Over 400 lines on purpose: the kernels share one row layout and their AVX2 and portable
 * variants must stay side by side, so a change to one is seen against the other.
 *
 * Templates are rows of `pixels` bytes with each region's pixels contiguous: region r
 * holds bytes bounds[r] .. bounds[r + 1] - 1. No Python API is used; the module init at
 * the end only lets the shared object be built as an ordinary setuptools extension.
 */
#include <stdint.h>

#include "../_simd.h"

/* Weighted total of one template's region sums, in a fixed order shared by all paths. */
static inline float weigh(const int32_t *sums, const float *weights, int32_t regions) {
    float part[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    int32_t r = 0;
    for (; r + 4 <= regions; r += 4)
        for (int32_t j = 0; j < 4; j++) part[j] += weights[r + j] * (float)sums[r + j];
    for (; r < regions; r++) part[0] += weights[r] * (float)sums[r];
    return (part[0] + part[1]) + (part[2] + part[3]);
}

static inline void store_sums(const int32_t *sums, int32_t regions, int64_t t, uint16_t *sums16, int32_t *sums32) {
    if (sums16) for (int32_t r = 0; r < regions; r++) sums16[t * regions + r] = (uint16_t)sums[r];
    if (sums32) for (int32_t r = 0; r < regions; r++) sums32[t * regions + r] = sums[r];
}

/* Sum of |a[i] - b[i]| over one region, the portable way (SSE2 on x86-64). */
static inline int32_t region_sad_sse2(const uint8_t *a, const uint8_t *b, int32_t length) {
    int32_t i = 0, sum = 0;
#if defined(SALIENCE_X86)
    __m128i wide = _mm_setzero_si128();
    for (; i + 16 <= length; i += 16)
        wide = _mm_add_epi64(wide, _mm_sad_epu8(_mm_loadu_si128((const __m128i *)(a + i)),
                                                _mm_loadu_si128((const __m128i *)(b + i))));
    for (; i + 8 <= length; i += 8)
        wide = _mm_add_epi64(wide, _mm_sad_epu8(_mm_loadl_epi64((const __m128i *)(a + i)),
                                                _mm_loadl_epi64((const __m128i *)(b + i))));
    sum = _mm_cvtsi128_si32(wide) + _mm_cvtsi128_si32(_mm_unpackhi_epi64(wide, wide));
#endif
    for (; i < length; i++) {
        int32_t d = (int32_t)a[i] - (int32_t)b[i];
        sum += d < 0 ? -d : d;
    }
    return sum;
}

static void region_sad_rows_sse2(const uint8_t *templates, int64_t first, int64_t last, int32_t pixels,
                                 const uint8_t *query, const int32_t *bounds, int32_t regions,
                                 const float *weights, uint16_t *sums16, int32_t *sums32, float *difference) {
    int32_t sums[256];
    for (int64_t t = first; t < last; t++) {
        const uint8_t *row = templates + t * (int64_t)pixels;
        for (int32_t r = 0; r < regions; r++)
            sums[r] = region_sad_sse2(row + bounds[r], query + bounds[r], bounds[r + 1] - bounds[r]);
        difference[t] = weigh(sums, weights, regions);
        store_sums(sums, regions, t, sums16, sums32);
    }
}

#if defined(SALIENCE_X86)
/* 0xFF for the first n bytes of a 32-byte load taken at tail_mask + 32 - n. */
static const uint8_t tail_mask[64] = {
    255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255,
    255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255};

/* Region sums of 4 accumulators of 64-bit lanes, as 4 int32 in one vector. */
__attribute__((target("avx2")))
static inline __m128i sum_lanes4(__m256i a, __m256i b, __m256i c, __m256i d) {
    __m256i ab = _mm256_add_epi64(_mm256_unpacklo_epi64(a, b), _mm256_unpackhi_epi64(a, b));
    __m256i cd = _mm256_add_epi64(_mm256_unpacklo_epi64(c, d), _mm256_unpackhi_epi64(c, d));
    __m256i sums = _mm256_add_epi64(_mm256_permute2x128_si256(ab, cd, 0x20), _mm256_permute2x128_si256(ab, cd, 0x31));
    /* lanes now a, b, c, d as 64-bit; keep their low 32 bits */
    return _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(sums, _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7)));
}

__attribute__((target("avx2")))
static inline __m256i region_wide(const uint8_t *a, const uint8_t *b, int32_t length) {
    int32_t i = 0;
    __m256i wide = _mm256_setzero_si256();
    for (; i + 32 <= length; i += 32)
        wide = _mm256_add_epi64(wide, _mm256_sad_epu8(_mm256_loadu_si256((const __m256i *)(a + i)),
                                                      _mm256_loadu_si256((const __m256i *)(b + i))));
    if (i < length) {
        __m256i keep = _mm256_loadu_si256((const __m256i *)(tail_mask + 32 - (length - i)));
        __m256i x = _mm256_and_si256(_mm256_loadu_si256((const __m256i *)(a + i)), keep);
        __m256i y = _mm256_and_si256(_mm256_loadu_si256((const __m256i *)(b + i)), keep);
        wide = _mm256_add_epi64(wide, _mm256_sad_epu8(x, y));
    }
    return wide;
}

/* AVX2 rows: each region in 32-byte steps, its last partial step masked, four regions'
 * totals reduced together. Reads up to 31 bytes past a region's end, so only rows with 32
 * readable bytes after them come here (and a query padded by 32 bytes). */
__attribute__((target("avx2")))
static void region_sad_rows_avx2(const uint8_t *templates, int64_t first, int64_t last, int32_t pixels,
                                 const uint8_t *query, const int32_t *bounds, int32_t regions,
                                 const float *weights, uint16_t *sums16, int32_t *sums32, float *difference) {
    int32_t sums[256 + 4];
    for (int64_t t = first; t < last; t++) {
        const uint8_t *row = templates + t * (int64_t)pixels;
        int32_t r = 0;
        for (; r + 4 <= regions; r += 4) {
            __m256i w0 = region_wide(row + bounds[r], query + bounds[r], bounds[r + 1] - bounds[r]);
            __m256i w1 = region_wide(row + bounds[r + 1], query + bounds[r + 1], bounds[r + 2] - bounds[r + 1]);
            __m256i w2 = region_wide(row + bounds[r + 2], query + bounds[r + 2], bounds[r + 3] - bounds[r + 2]);
            __m256i w3 = region_wide(row + bounds[r + 3], query + bounds[r + 3], bounds[r + 4] - bounds[r + 3]);
            _mm_storeu_si128((__m128i *)(sums + r), sum_lanes4(w0, w1, w2, w3));
        }
        for (; r < regions; r++) {
            __m256i w = region_wide(row + bounds[r], query + bounds[r], bounds[r + 1] - bounds[r]);
            __m128i half = _mm_add_epi64(_mm256_castsi256_si128(w), _mm256_extracti128_si256(w, 1));
            sums[r] = _mm_cvtsi128_si32(half) + _mm_cvtsi128_si32(_mm_unpackhi_epi64(half, half));
        }
        difference[t] = weigh(sums, weights, regions);
        store_sums(sums, regions, t, sums16, sums32);
    }
}
#endif

/* Rows whose regions all start at multiples of 8 bytes (e.g. 48 x 16 on the 3 x 6 grid):
 * each 8-byte group's SAD (one vpsadbw lane) belongs to one region, so the weighted sum is
 * taken over groups, with no per-region reduction. It is accumulated in float64 (exact
 * integer SADs, float32 weights), four chunks of 32 bytes in four accumulators, in one
 * association on every path, and rounded once to float32. */
#define GROUP_MAX_BYTES 4096

static int groups_fit(const int32_t *bounds, int32_t regions, int32_t pixels) {
    if (pixels > GROUP_MAX_BYTES || pixels % 8 != 0) return 0;
    for (int32_t r = 0; r <= regions; r++)
        if (bounds[r] % 8 != 0) return 0;
    return bounds[regions] == pixels;
}

/* The weight of every 8-byte group, up to a whole number of 32-byte chunks (0 past the row). */
static void group_weights(const int32_t *bounds, int32_t regions, const float *weights, int32_t pixels,
                          double *out) {
    int32_t groups = (pixels + 31) / 32 * 4;
    for (int32_t g = 0; g < groups; g++) out[g] = 0.0;
    for (int32_t r = 0; r < regions; r++)
        for (int32_t g = bounds[r] / 8; g < bounds[r + 1] / 8; g++) out[g] = (double)weights[r];
}

static float group_row(const uint8_t *row, const uint8_t *query, int32_t pixels, const double *group_weight) {
    double accumulator[4][4] = {{0.0}};
    for (int32_t c = 0; c < (pixels + 31) / 32; c++)
        for (int32_t lane = 0; lane < 4; lane++) {
            int32_t sum = 0;
            for (int32_t i = 32 * c + 8 * lane; i < 32 * c + 8 * lane + 8 && i < pixels; i++) {
                int32_t d = (int32_t)row[i] - (int32_t)query[i];
                sum += d < 0 ? -d : d;
            }
            accumulator[c % 4][lane] += group_weight[4 * c + lane] * (double)sum;
        }
    double lane[4];
    for (int32_t l = 0; l < 4; l++)
        lane[l] = (accumulator[0][l] + accumulator[1][l]) + (accumulator[2][l] + accumulator[3][l]);
    return (float)((lane[0] + lane[2]) + (lane[1] + lane[3]));
}

#if defined(SALIENCE_X86)
/* Weighted SADs of one 32-byte chunk's four 8-byte groups, as float64. */
__attribute__((target("avx2")))
static inline __m256d group_chunk(__m256i row, __m256i query, __m256d weight) {
    const __m256i magic = _mm256_set1_epi64x(0x4330000000000000LL);  /* 2^52: exact int -> double */
    __m256d sums = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(_mm256_sad_epu8(row, query), magic)),
                                 _mm256_castsi256_pd(magic));
    return _mm256_mul_pd(sums, weight);
}

__attribute__((target("avx2")))
static inline float group_total(const __m256d *a) {
    __m256d lanes = _mm256_add_pd(_mm256_add_pd(a[0], a[1]), _mm256_add_pd(a[2], a[3]));
    __m128d pair = _mm_add_pd(_mm256_castpd256_pd128(lanes), _mm256_extractf128_pd(lanes, 1));
    return (float)_mm_cvtsd_f64(_mm_add_sd(pair, _mm_unpackhi_pd(pair, pair)));
}

/* group_row on AVX2 for rows first..last-1 (each followed by 32 readable bytes). */
__attribute__((target("avx2")))
static void group_rows_avx2(const uint8_t *templates, int64_t first, int64_t last, int32_t pixels,
                            const uint8_t *query, const double *group_weight, float *difference) {
    int32_t full = pixels / 32;
    const __m256i all = _mm256_set1_epi8(-1);
    const __m256i tail = _mm256_loadu_si256((const __m256i *)(tail_mask + 32 - pixels % 32));
#define GROUP_STEP(j, offset, keep)                                                                      \
    a[j] = _mm256_add_pd(a[j], group_chunk(                                                              \
        _mm256_and_si256(_mm256_loadu_si256((const __m256i *)(row + (offset))), keep),                   \
        _mm256_and_si256(_mm256_loadu_si256((const __m256i *)(query + (offset))), keep),                 \
        _mm256_loadu_pd(group_weight + (offset) / 8)))
    for (int64_t t = first; t < last; t++) {
        const uint8_t *row = templates + t * (int64_t)pixels;
        __m256d a[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};
        int32_t c = 0;
        for (; c + 4 <= full; c += 4) {
            GROUP_STEP(0, 32 * c, all);
            GROUP_STEP(1, 32 * c + 32, all);
            GROUP_STEP(2, 32 * c + 64, all);
            GROUP_STEP(3, 32 * c + 96, all);
        }
        for (int32_t j = 0; c + j < full; j++) GROUP_STEP(j, 32 * (c + j), all);
        if (pixels % 32) GROUP_STEP(full % 4, 32 * full, tail);
        difference[t] = group_total(a);
    }
#undef GROUP_STEP
}
#endif

/* Per-region sums of absolute differences of `count` templates to one query, and their
 * weighted sum (difference[t] = sum_r weights[r] * sums[t][r]: in weigh()'s order, or over
 * 8-byte groups in float64 when no sums are asked for and the regions start at multiples of
 * 8 bytes). `sums16` (uint16) or `sums32` (int32) receives the sums; either may be NULL.
 * `query` must have 32 readable bytes past its `pixels`. */
void salience_region_sad(const uint8_t *templates, int64_t count, int32_t pixels, const uint8_t *query,
                         const int32_t *bounds, int32_t regions, const float *weights,
                         uint16_t *sums16, int32_t *sums32, float *difference) {
    int64_t fast = 0;  /* rows for the AVX2 path: those followed by >= 32 bytes of the store */
#if defined(SALIENCE_X86)
    if (__builtin_cpu_supports("avx2")) {
        fast = count - (32 + pixels - 1) / pixels;
        if (fast < 0) fast = 0;
    }
#endif
    if (!sums16 && !sums32 && groups_fit(bounds, regions, pixels)) {
        double group_weight[GROUP_MAX_BYTES / 8];
        group_weights(bounds, regions, weights, pixels, group_weight);
#if defined(SALIENCE_X86)
        if (fast) group_rows_avx2(templates, 0, fast, pixels, query, group_weight, difference);
#endif
        for (int64_t t = fast; t < count; t++)
            difference[t] = group_row(templates + t * (int64_t)pixels, query, pixels, group_weight);
        return;
    }
#if defined(SALIENCE_X86)
    if (fast) region_sad_rows_avx2(templates, 0, fast, pixels, query, bounds, regions, weights, sums16, sums32,
                                   difference);
#endif
    region_sad_rows_sse2(templates, fast, count, pixels, query, bounds, regions, weights, sums16, sums32,
                         difference);
}

#define PATH_BLOCK 256
#define PATH_LANES 64
#define PATH_MAX_SLOPES 256
#define PATH_MAX_FRAMES 1024

/* For end templates e .. e + PATH_LANES - 1: the path sums over frames (k in order) of
 * origin[k][e + j]; where smaller than best[j], they replace it and velocity[j] = slope. */
static void path_lanes(const float *const *origin, int32_t frames, int64_t e, float slope, float *best,
                       float *velocity) {
    float sum[PATH_LANES];
    for (int32_t j = 0; j < PATH_LANES; j++) sum[j] = 0.0f;
    for (int32_t k = 0; k < frames; k++)
        for (int32_t j = 0; j < PATH_LANES; j++) sum[j] += origin[k][e + j];
    for (int32_t j = 0; j < PATH_LANES; j++) {
        int better = sum[j] < best[j];
        best[j] = better ? sum[j] : best[j];
        velocity[j] = better ? slope : velocity[j];
    }
}

#if defined(SALIENCE_X86)
__attribute__((target("avx2")))
static void path_lanes_avx2(const float *const *origin, int32_t frames, int64_t e, float slope, float *best,
                            float *velocity) {
    __m256 a[PATH_LANES / 8];
    for (int32_t j = 0; j < PATH_LANES / 8; j++) a[j] = _mm256_setzero_ps();
    for (int32_t k = 0; k < frames; k++) {
        const float *column = origin[k] + e;
        for (int32_t j = 0; j < PATH_LANES / 8; j++) a[j] = _mm256_add_ps(a[j], _mm256_loadu_ps(column + 8 * j));
    }
    __m256 v = _mm256_set1_ps(slope);
    for (int32_t j = 0; j < PATH_LANES / 8; j++) {
        __m256 old = _mm256_loadu_ps(best + 8 * j);
        __m256 better = _mm256_cmp_ps(a[j], old, _CMP_LT_OQ);
        _mm256_storeu_ps(best + 8 * j, _mm256_blendv_ps(old, a[j], better));
        _mm256_storeu_ps(velocity + 8 * j, _mm256_blendv_ps(_mm256_loadu_ps(velocity + 8 * j), v, better));
    }
}
#endif

/* The older frames' part of the sequence search (path_scores in scoring.py): for every end
 * template e in lo..hi-1 and slope v, the float32 sum over frames k = 0 .. older - 1 (oldest
 * first) of columns[k][e - offsets[v][k] - starts[k]] where that entry exists. The smallest
 * sum over slopes (first slope wins ties) goes to best[e - lo], the slope's
 * offsets[v][0] / max(frames - 1, 1) to best_velocity[e - lo]. `offsets` is (slopes, frames);
 * the newest frame (offset 0 on every slope) is left out, since adding it cannot change
 * which slope is best. Blocks of end templates are done one at a time so their stretch of
 * every column stays in L1 across slopes. Returns -1 (nothing written) beyond
 * PATH_MAX_SLOPES slopes or PATH_MAX_FRAMES frames, or when older > frames. */
int32_t salience_path_partial(const float *const *columns, const int64_t *starts, const int64_t *sizes,
                              int32_t older, const int64_t *offsets, int32_t frames, int32_t slopes, int64_t lo,
                              int64_t hi, float *best, float *best_velocity) {
    if (slopes > PATH_MAX_SLOPES || frames > PATH_MAX_FRAMES || slopes < 1 || frames < 1 || older < 0
        || older > frames)
        return -1;
    const float *origin[PATH_MAX_FRAMES];
    void (*lanes)(const float *const *, int32_t, int64_t, float, float *, float *) = path_lanes;
#if defined(SALIENCE_X86)
    if (__builtin_cpu_supports("avx2")) lanes = path_lanes_avx2;
#endif
    int64_t inner_lo[PATH_MAX_SLOPES], inner_hi[PATH_MAX_SLOPES];
    float velocity[PATH_MAX_SLOPES];
    double span = frames > 1 ? frames - 1 : 1;
    for (int32_t v = 0; v < slopes; v++) {
        const int64_t *back = offsets + (int64_t)v * frames;
        velocity[v] = (float)((double)back[0] / span);
        inner_lo[v] = lo;  /* end templates whose whole path lies inside every column */
        inner_hi[v] = hi;
        for (int32_t k = 0; k < older; k++) {
            if (starts[k] + back[k] > inner_lo[v]) inner_lo[v] = starts[k] + back[k];
            if (starts[k] + sizes[k] + back[k] < inner_hi[v]) inner_hi[v] = starts[k] + sizes[k] + back[k];
        }
    }
    for (int64_t e = 0; e < hi - lo; e++) {
        best[e] = __builtin_inff();
        best_velocity[e] = 0.0f;
    }
    for (int64_t block = lo; block < hi; block += PATH_BLOCK) {
        int64_t end = block + PATH_BLOCK < hi ? block + PATH_BLOCK : hi;
        for (int32_t v = 0; v < slopes; v++) {
            const int64_t *back = offsets + (int64_t)v * frames;
            for (int32_t k = 0; k < older; k++) origin[k] = columns[k] - starts[k] - back[k];
            int64_t fast_lo = inner_lo[v] > block ? inner_lo[v] : block;
            int64_t fast_hi = inner_hi[v] < end ? inner_hi[v] : end;
            if (fast_hi < fast_lo) fast_hi = fast_lo;
            fast_hi = fast_lo + (fast_hi - fast_lo) / PATH_LANES * PATH_LANES;
            for (int64_t e = fast_lo; e < fast_hi; e += PATH_LANES)
                lanes(origin, older, e, velocity[v], best + (e - lo), best_velocity + (e - lo));
            for (int64_t e = block; e < end; e++) {  /* near the columns' ends: entry by entry */
                if (e == fast_lo && fast_hi > fast_lo) e = fast_hi;
                if (e >= end) break;
                float sum = 0.0f;
                for (int32_t k = 0; k < older; k++) {
                    int64_t index = e - back[k] - starts[k];
                    if (index >= 0 && index < sizes[k]) sum += columns[k][index];
                }
                if (sum < best[e - lo]) {
                    best[e - lo] = sum;
                    best_velocity[e - lo] = velocity[v];
                }
            }
        }
    }
    return 0;
}

static void swap_double(double *a, double *b) {
    double t = *a;
    *a = *b;
    *b = t;
}

/* The k-th smallest of values[0..n-1] (reorders values). */
static double select_kth(double *values, int64_t n, int64_t k) {
    int64_t left = 0, right = n - 1;
    while (right > left) {
        int64_t middle = left + (right - left) / 2;
        if (values[middle] < values[left]) swap_double(values + middle, values + left);
        if (values[right] < values[left]) swap_double(values + right, values + left);
        if (values[right] < values[middle]) swap_double(values + right, values + middle);
        double pivot = values[middle];
        int64_t i = left, j = right;
        while (i <= j) {
            while (values[i] < pivot) i++;
            while (values[j] > pivot) j--;
            if (i <= j) {
                swap_double(values + i, values + j);
                i++;
                j--;
            }
        }
        if (k <= j) right = j;
        else if (k >= i) left = i;
        else return values[k];
    }
    return values[k];
}

/* Mean and standard deviation of the finite entries low..high-1, from prefix sums of
 * their count (c0), values (c1) and squares (c2). */
static inline void window_stats(const double *c0, const double *c1, const double *c2, int64_t low,
                                int64_t high, double *mean, double *spread) {
    double count = c0[high] - c0[low];
    count = count < 1.0 ? 1.0 : count;
    double m = (c1[high] - c1[low]) / count;
    double variance = (c2[high] - c2[low]) / count - m * m;
    *mean = m;
    *spread = __builtin_sqrt(variance > 0.0 ? variance : 0.0);
}

#if defined(SALIENCE_X86)
/* window_stats of windows low + t .. high + t - 1 (prefix indices) into mean[t], spread[t]
 * for t = 0 .. (the last full vector before count); the same operations in the same order.
 * Returns the next t. */
__attribute__((target("avx2")))
static int64_t window_stats_avx2(const double *c0, const double *c1, const double *c2, int64_t low, int64_t high,
                                 int64_t count, double *mean, double *spread) {
    const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
    int64_t t = 0;
    for (; t + 4 <= count; t += 4) {
        __m256d n = _mm256_sub_pd(_mm256_loadu_pd(c0 + high + t), _mm256_loadu_pd(c0 + low + t));
        n = _mm256_blendv_pd(n, one, _mm256_cmp_pd(n, one, _CMP_LT_OQ));
        __m256d m = _mm256_div_pd(_mm256_sub_pd(_mm256_loadu_pd(c1 + high + t), _mm256_loadu_pd(c1 + low + t)), n);
        __m256d squares = _mm256_sub_pd(_mm256_loadu_pd(c2 + high + t), _mm256_loadu_pd(c2 + low + t));
        __m256d variance = _mm256_sub_pd(_mm256_div_pd(squares, n), _mm256_mul_pd(m, m));
        variance = _mm256_blendv_pd(zero, variance, _mm256_cmp_pd(variance, zero, _CMP_GT_OQ));
        _mm256_storeu_pd(mean + t, m);
        _mm256_storeu_pd(spread + t, _mm256_sqrt_pd(variance));
    }
    return t;
}
#endif

/* Local mean and standard deviation over the `window` entries centred on i (clipped to the
 * column's n entries; non-finite entries not counted) into mean[i] and spread[i], for i in
 * first..last-1. Reads column[first - window / 2 .. last + window - window / 2 - 1] (clipped);
 * `scratch` holds 3 * (last - first + window + 1) doubles. Returns 0, or -1 on a bad range. */
int32_t salience_window_stats(const float *column, int64_t n, int32_t window, int64_t first, int64_t last,
                              double *mean, double *spread, double *scratch) {
    if (window < 1 || first < 0 || last > n || first > last) return -1;
    int64_t half = window / 2, rest = window - half;
    int64_t origin = first - half < 0 ? 0 : first - half, end = last + rest > n ? n : last + rest;
    int64_t length = end - origin;
    double *c0 = scratch, *c1 = c0 + length + 1, *c2 = c1 + length + 1;
    c0[0] = c1[0] = c2[0] = 0.0;
    for (int64_t i = 0; i < length; i++) {
        double x = column[origin + i];
        int valid = x - x == 0.0;
        double v = valid ? x : 0.0;
        c0[i + 1] = c0[i] + (valid ? 1.0 : 0.0);
        c1[i + 1] = c1[i] + v;
        c2[i + 1] = c2[i] + v * v;
    }
    /* entries whose window is not clipped: first_inner .. last_inner - 1 */
    int64_t first_inner = first > half ? first : (half < last ? half : last);
    int64_t last_inner = last < n - rest ? last : (n - rest > first_inner ? n - rest : first_inner);
    for (int64_t i = first; i < first_inner; i++)
        window_stats(c0, c1, c2, (i - half < 0 ? 0 : i - half) - origin, (i + rest > n ? n : i + rest) - origin,
                     mean + i, spread + i);
    int64_t i = first_inner;
#if defined(SALIENCE_X86)
    if (__builtin_cpu_supports("avx2"))
        i += window_stats_avx2(c0, c1, c2, first_inner - half - origin, first_inner + rest - origin,
                               last_inner - first_inner, mean + first_inner, spread + first_inner);
#endif
    for (; i < last_inner; i++) window_stats(c0, c1, c2, i - half - origin, i + rest - origin, mean + i, spread + i);
    for (i = last_inner > first_inner ? last_inner : first_inner; i < last; i++)
        window_stats(c0, c1, c2, (i - half < 0 ? 0 : i - half) - origin, (i + rest > n ? n : i + rest) - origin,
                     mean + i, spread + i);
    return 0;
}

/* The contrast floor max(std_floor * typical, 1e-9), `typical` the median of spread[i]
 * over the finite column entries among every `stride`-th one (numpy's median: the mean of
 * the two middle values for an even count). `scratch` holds n / stride + 1 doubles. */
double salience_contrast_floor(const float *column, const double *spread, int64_t n, int64_t stride,
                               double std_floor, double *scratch) {
    int64_t finite = 0;
    for (int64_t i = 0; i < n; i += stride) {
        double x = column[i];
        if (x - x == 0.0) scratch[finite++] = spread[i];
    }
    double typical = 0.0;
    if (finite > 0) {
        int64_t k = finite / 2;
        typical = select_kth(scratch, finite, k);
        if (finite % 2 == 0) {
            double lower = scratch[0];  /* the largest of the k below the k-th */
            for (int64_t i = 1; i < k; i++) lower = scratch[i] > lower ? scratch[i] : lower;
            typical = (lower + typical) / 2.0;
        }
    }
    return std_floor * typical > 1e-9 ? std_floor * typical : 1e-9;
}

/* out[i] = (column[i] - mean[i]) / max(spread[i], floor), float32, for i in first..last-1. */
SALIENCE_CLONES
void salience_contrast_apply(const float *column, const double *mean, const double *spread, int64_t first,
                             int64_t last, double floor, float *out) {
    for (int64_t i = first; i < last; i++)
        out[i] = (float)(((double)column[i] - mean[i]) / (spread[i] > floor ? spread[i] : floor));
}

/* Local contrast enhancement, as enhance_contrast in scoring.py (same float64 steps), on
 * one thread: salience_window_stats over the whole column, salience_contrast_floor, then
 * salience_contrast_apply. `scratch` holds 5 * n + 3 doubles. Returns 0, or -1 when
 * window < 1 or stride < 1. */
int32_t salience_enhance(const float *column, int64_t n, int32_t window, double std_floor, int64_t stride,
                         float *out, double *scratch) {
    if (window < 1 || stride < 1) return -1;
    double *mean = scratch, *spread = mean + n;
    if (salience_window_stats(column, n, window, 0, n, mean, spread, spread + n) != 0) return -1;
    double floor = salience_contrast_floor(column, spread, n, stride, std_floor, spread + n);
    salience_contrast_apply(column, mean, spread, 0, n, floor, out);
    return 0;
}

#ifdef SALIENCE_PYTHON_MODULE
#include <Python.h>
static struct PyModuleDef salience_kernels_module = {PyModuleDef_HEAD_INIT, "_kernels",
    "C kernels of salience_ros.core.seqslam (called through ctypes).", -1, NULL};
PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&salience_kernels_module); }
#endif
