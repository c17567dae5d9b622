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
 * least. Part of the ucs kernels' shared object. Sums are float64 over float32 inputs, so they
 * are exact in any order (unless the inputs span more than 2**24 in magnitude) and equal numpy's
 * matrix product; ties go to the first template, as numpy's argmin. Each condition's sum is
 * three lookups per template: the partial sums of its regions in each group of six, tabled per
 * frame for the groups' masks in use. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define SALIENCE_X86 1
#define SALIENCE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SALIENCE_CLONES
#endif

#define LANES 8
#define GROUP 6    /* regions per lookup table: 64 rows of partial sums */
#define TILE 256   /* templates per tile: a tile's tables stay in the L2 cache */

/* Row m of a group's table over one tile (the sum of its regions in m): row m without its
 * highest bit plus that region, each row one pass of adds, built once per tile. */
SALIENCE_CLONES
static const double *build_row(double *table, const double *weighted, int64_t templates,
                               int64_t width, uint64_t m, uint8_t *built, const double *zero) {
    double *row = table + (int64_t)m * TILE;
    if (built[m]) return row;
    int high = 63 - __builtin_clzll(m);
    uint64_t rest = m & ~((uint64_t)1 << high);
    const double *base =
        rest ? build_row(table, weighted, templates, width, rest, built, zero) : zero;
    const double *w = weighted + (int64_t)high * templates;
    for (int64_t t = 0; t < width; t++) row[t] = base[t] + w[t];
    built[m] = 1;
    return row;
}

/* Lane-parallel running minimum of a[t] + b[t] + c[t] + d[t] over one tile's whole lanes;
 * arguments kept as doubles so the compare and both blends vectorise together. */
static void tile_minimum_portable(const double *a, const double *b, const double *c,
                                  const double *d, int64_t width, double offset,
                                  double *lane_min, double *lane_arg) {
    for (int64_t t = 0; t + LANES <= width; t += LANES)
        for (int l = 0; l < LANES; l++) {
            double s = ((a[t + l] + b[t + l]) + c[t + l]) + d[t + l];
            if (s < lane_min[l]) { lane_min[l] = s; lane_arg[l] = offset + (double)(t + l); }
        }
}

#if defined(SALIENCE_X86)
__attribute__((target("avx2")))
static void tile_minimum_avx2(const double *a, const double *b, const double *c,
                              const double *d, int64_t width, double offset,
                              double *lane_min, double *lane_arg) {
    __m256d low0 = _mm256_loadu_pd(lane_min), low1 = _mm256_loadu_pd(lane_min + 4);
    __m256d at0 = _mm256_loadu_pd(lane_arg), at1 = _mm256_loadu_pd(lane_arg + 4);
    __m256d here0 = _mm256_setr_pd(offset, offset + 1.0, offset + 2.0, offset + 3.0);
    __m256d four = _mm256_set1_pd(4.0), eight = _mm256_set1_pd(8.0);
    __m256d here1 = _mm256_add_pd(here0, four);
    for (int64_t t = 0; t + LANES <= width; t += LANES) {
        __m256d s0 = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(a + t),
            _mm256_loadu_pd(b + t)), _mm256_loadu_pd(c + t)), _mm256_loadu_pd(d + t));
        __m256d s1 = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(a + t + 4),
            _mm256_loadu_pd(b + t + 4)), _mm256_loadu_pd(c + t + 4)), _mm256_loadu_pd(d + t + 4));
        __m256d less0 = _mm256_cmp_pd(s0, low0, _CMP_LT_OQ);
        __m256d less1 = _mm256_cmp_pd(s1, low1, _CMP_LT_OQ);
        low0 = _mm256_blendv_pd(low0, s0, less0);
        low1 = _mm256_blendv_pd(low1, s1, less1);
        at0 = _mm256_blendv_pd(at0, here0, less0);
        at1 = _mm256_blendv_pd(at1, here1, less1);
        here0 = _mm256_add_pd(here0, eight);
        here1 = _mm256_add_pd(here1, eight);
    }
    _mm256_storeu_pd(lane_min, low0); _mm256_storeu_pd(lane_min + 4, low1);
    _mm256_storeu_pd(lane_arg, at0); _mm256_storeu_pd(lane_arg + 4, at1);
}
#endif

/* Lane-parallel running minimum of a[t] + b[t] + c[t] + d[t] over one tile's whole lanes
 * (lane l sees templates l, l + 8, ...; the first of equal sums stays). */
static void tile_minimum(const double *a, const double *b, const double *c, const double *d,
                         int64_t width, double offset, double *lane_min, double *lane_arg) {
#if defined(SALIENCE_X86)
    static int avx2 = -1;
    if (avx2 < 0) avx2 = __builtin_cpu_supports("avx2") ? 1 : 0;
    if (avx2) { tile_minimum_avx2(a, b, c, d, width, offset, lane_min, lane_arg); return; }
#endif
    tile_minimum_portable(a, b, c, d, width, offset, lane_min, lane_arg);
}

/* weighted: regions x templates (row r = region r's differences to every template);
 * care: conditions x words bits (bit r = region r used); best, best_sum: per condition.
 * tables: (ceil(regions / 6) * 64 + 1) x 256 scratch (a tile's tables, the last row zeros);
 * state: conditions x 16 scratch (lane minima and their templates). At most 24 regions (four
 * groups); returns 0, or -1 when there are more. */
int32_t salience_best_templates(const double *weighted, int64_t templates, int64_t regions,
                                const uint64_t *care, int64_t conditions, int64_t words,
                                double *tables, double *state, int64_t *best, double *best_sum) {
    int64_t groups = (regions + GROUP - 1) / GROUP;
    if (groups > 4) return -1;
    double *zero = tables + groups * 64 * TILE;
    for (int64_t t = 0; t < TILE; t++) zero[t] = 0.0;
    for (int64_t i = 0; i < conditions; i++)
        for (int l = 0; l < LANES; l++) { state[i * 2 * LANES + l] = INFINITY; state[i * 2 * LANES + LANES + l] = -1.0; }
    for (int64_t i = 0; i < conditions; i++) { best[i] = -1; best_sum[i] = INFINITY; }
    int64_t whole = templates - templates % LANES;  /* the rest is scanned one by one */
    for (int64_t start = 0; start < whole; start += TILE) {
        int64_t width = whole - start < TILE ? whole - start : TILE;
        uint8_t built[4][64];
        memset(built, 0, sizeof(built));
        for (int64_t i = 0; i < conditions; i++) {
            const double *rows[4] = {zero, zero, zero, zero};
            for (int64_t g = 0; g < groups; g++) {
                int64_t first = g * GROUP, bits = regions - first < GROUP ? regions - first : GROUP;
                uint64_t m = 0;
                for (int64_t k = 0; k < bits; k++) {
                    int64_t r = first + k;
                    m |= ((care[i * words + (r >> 6)] >> (r & 63)) & 1) << k;
                }
                if (m) rows[g] = build_row(tables + g * 64 * TILE, weighted + first * templates + start,
                                           templates, width, m, built[g], zero);
            }
            double *lane = state + i * 2 * LANES;
            tile_minimum(rows[0], rows[1], rows[2], rows[3], width, (double)start, lane, lane + LANES);
        }
    }
    for (int64_t i = 0; i < conditions; i++) {
        const double *lane_min = state + i * 2 * LANES, *lane_arg = lane_min + LANES;
        double minimum = INFINITY, arg = -1.0;
        for (int l = 0; l < LANES; l++)
            if (lane_arg[l] >= 0.0 && (lane_min[l] < minimum || (lane_min[l] == minimum && lane_arg[l] < arg))) {
                minimum = lane_min[l];
                arg = lane_arg[l];
            }
        for (int64_t t = whole; t < templates; t++) {  /* later than every lane's: strictly less */
            double sum = 0.0;
            for (int64_t r = 0; r < regions; r++)
                if ((care[i * words + (r >> 6)] >> (r & 63)) & 1) sum += weighted[r * templates + t];
            if (sum < minimum) { minimum = sum; arg = (double)t; }
        }
        best[i] = arg < 0.0 ? 0 : (int64_t)arg;
        best_sum[i] = minimum;
    }
    return 0;
}
