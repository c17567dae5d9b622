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

/* The salience learner's matching step (salience.SalienceLearner._best_templates): for each
 * condition (a set of regions), the template whose summed region differences over the set are
 * least. Part of the ucs kernels' shared object. The inputs are whole numbers in float32 and
 * every condition's sum is below 2**24 (the learner scales them so), so every sum is exact in
 * any order and equals numpy's float32 matrix product; ties go to the first template, as
 * numpy's argmin. Each condition's sum is at most four lookups per template: the partial sums of
 * its regions in each group of six, tabled per tile of templates for the groups' masks in use.
 * A tile's least sum is found first; only a tile that beats the condition's best so far is
 * scanned again for the first template that has it. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "../_simd.h"

#define GROUP 6    /* regions per lookup table: 64 rows of partial sums */
#define TILE 512   /* templates per tile: a tile's tables stay in the L2 cache */

/* Row m of a group's table over one tile (the sum of its regions in m): row m without its
 * highest bit plus that region, each row one pass of adds, built once per tile; a row of one
 * region is that region's own. */
SALIENCE_CLONES
static const float *build_row(float *table, const float *region_major, int64_t templates,
                              int64_t width, uint64_t m, uint8_t *built) {
    int high = 63 - __builtin_clzll(m);
    const float *w = region_major + (int64_t)high * templates;
    uint64_t rest = m & ~((uint64_t)1 << high);
    if (!rest) return w;
    float *row = table + (int64_t)m * TILE;
    if (built[m]) return row;
    const float *base = build_row(table, region_major, templates, width, rest, built);
    for (int64_t t = 0; t < width; t++) row[t] = base[t] + w[t];
    built[m] = 1;
    return row;
}

static float tile_least_portable(const float *a, const float *b, const float *c,
                                 const float *d, int64_t width) {
    float least = INFINITY;
    for (int64_t t = 0; t < width; t++) {
        float s = ((a[t] + b[t]) + c[t]) + (d ? d[t] : 0.0f);
        least = s < least ? s : least;
    }
    return least;
}

static int64_t first_equal_portable(const float *a, const float *b, const float *c,
                                    const float *d, int64_t width, float value) {
    for (int64_t t = 0; t < width; t++)
        if (((a[t] + b[t]) + c[t]) + (d ? d[t] : 0.0f) == value) return t;
    return 0;
}

#if defined(SALIENCE_X86)
#define SUM8(t) (d ? _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_loadu_ps(a + (t)), \
    _mm256_loadu_ps(b + (t))), _mm256_loadu_ps(c + (t))), _mm256_loadu_ps(d + (t))) \
    : _mm256_add_ps(_mm256_add_ps(_mm256_loadu_ps(a + (t)), _mm256_loadu_ps(b + (t))), \
    _mm256_loadu_ps(c + (t))))

/* Four independent running minima of eight lanes each, then the rest one by one. */
__attribute__((target("avx2")))
static float tile_least_avx2(const float *a, const float *b, const float *c, const float *d,
                             int64_t width) {
    __m256 m0 = _mm256_set1_ps(INFINITY), m1 = m0, m2 = m0, m3 = m0;
    int64_t t = 0;
    for (; t + 32 <= width; t += 32) {
        m0 = _mm256_min_ps(m0, SUM8(t));
        m1 = _mm256_min_ps(m1, SUM8(t + 8));
        m2 = _mm256_min_ps(m2, SUM8(t + 16));
        m3 = _mm256_min_ps(m3, SUM8(t + 24));
    }
    for (; t + 8 <= width; t += 8) m0 = _mm256_min_ps(m0, SUM8(t));
    __m256 m = _mm256_min_ps(_mm256_min_ps(m0, m1), _mm256_min_ps(m2, m3));
    __m128 h = _mm_min_ps(_mm256_castps256_ps128(m), _mm256_extractf128_ps(m, 1));
    h = _mm_min_ps(h, _mm_movehl_ps(h, h));
    h = _mm_min_ss(h, _mm_shuffle_ps(h, h, 1));
    float least = _mm_cvtss_f32(h);
    for (; t < width; t++) {
        float s = ((a[t] + b[t]) + c[t]) + (d ? d[t] : 0.0f);
        least = s < least ? s : least;
    }
    return least;
}

__attribute__((target("avx2")))
static int64_t first_equal_avx2(const float *a, const float *b, const float *c, const float *d,
                                int64_t width, float value) {
    __m256 v = _mm256_set1_ps(value);
    int64_t t = 0;
    for (; t + 8 <= width; t += 8) {
        int hits = _mm256_movemask_ps(_mm256_cmp_ps(SUM8(t), v, _CMP_EQ_OQ));
        if (hits) return t + __builtin_ctz((unsigned)hits);
    }
    for (; t < width; t++)
        if (((a[t] + b[t]) + c[t]) + (d ? d[t] : 0.0f) == value) return t;
    return 0;
}

#endif

/* 1 when this processor runs AVX2 (AVX-512 was slower here: measured). */
static int avx2_in_use(void) {
#if defined(SALIENCE_X86)
    static int avx2 = -1;
    if (avx2 < 0) avx2 = __builtin_cpu_supports("avx2") ? 1 : 0;
    return avx2;
#else
    return 0;
#endif
}

/* The least of a[t] + b[t] + c[t] + d[t] over one tile. */
static float tile_least(const float *a, const float *b, const float *c, const float *d,
                        int64_t width) {
#if defined(SALIENCE_X86)
    if (avx2_in_use()) return tile_least_avx2(a, b, c, d, width);
#endif
    return tile_least_portable(a, b, c, d, width);
}

/* The first t of one tile whose a[t] + b[t] + c[t] + d[t] is value. */
static int64_t first_equal(const float *a, const float *b, const float *c, const float *d,
                           int64_t width, float value) {
#if defined(SALIENCE_X86)
    if (avx2_in_use()) return first_equal_avx2(a, b, c, d, width, value);
#endif
    return first_equal_portable(a, b, c, d, width, value);
}

/* region_major: regions x templates whole numbers (row r = region r's differences to every
 * template), each condition's sum below 2**24; care: conditions x words bits (bit r = region r
 * used); best, best_sum: per condition (the first least template and its sum). tables:
 * (ceil(regions / 6) * 64 + 1) x 512 floats of scratch (a tile's tables, the last row zeros).
 * At most 24 regions (four groups); returns 0, or -1 when there are more. */
int32_t salience_best_templates(const float *region_major, int64_t templates, int64_t regions,
                                const uint64_t *care, int64_t conditions, int64_t words,
                                float *tables, int64_t *best, double *best_sum) {
    int64_t groups = (regions + GROUP - 1) / GROUP;
    if (groups > 4) return -1;
    float *zero = tables + groups * 64 * TILE;
    for (int64_t t = 0; t < TILE; t++) zero[t] = 0.0f;
    for (int64_t i = 0; i < conditions; i++) { best[i] = 0; best_sum[i] = INFINITY; }
    for (int64_t start = 0; start < templates; start += TILE) {
        int64_t width = templates - start < TILE ? templates - start : TILE;
        uint8_t built[4][64];
        memset(built, 0, sizeof(built));
        for (int64_t i = 0; i < conditions; i++) {
            const float *rows[4] = {zero, zero, zero, groups > 3 ? zero : NULL};
            uint64_t used = care[i * words] & ((~(uint64_t)0) >> (64 - regions));  /* <= 24 */
            for (int64_t g = 0; g < groups; g++) {
                uint64_t m = (used >> (g * GROUP)) & 63;
                if (m) rows[g] = build_row(tables + g * 64 * TILE,
                                           region_major + g * GROUP * templates + start,
                                           templates, width, m, built[g]);
            }
            float least = tile_least(rows[0], rows[1], rows[2], rows[3], width);
            if ((double)least < best_sum[i]) {  /* strictly: an earlier tile keeps a tie */
                int64_t at = first_equal(rows[0], rows[1], rows[2], rows[3], width, least);
                best[i] = start + at;
                best_sum[i] = (double)least;
            }
        }
    }
    return 0;
}
