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

/* A training frame's terms for the salience learner (salience.SalienceLearner._frame_terms is the
 * twin): the pixel-weighted region differences scaled by a power of two and rounded to whole
 * numbers, region by region, with each region's sum S and the regions' Gram matrix G over the
 * templates. Whole numbers below 2**53: exact in any order, so both agree to the bit. Part of the
 * ucs kernels' shared object. */
#include <math.h>
#include <stdint.h>

#include "../_simd.h"

/* The exponent e with largest * 2**e <= 2**limit_log2, at most 127 (2**e a float32); 0 when
 * largest is 0. SalienceLearner._exponent is its twin. */
static int32_t scale_exponent(double largest, int32_t limit_log2) {
    if (!(largest > 0.0)) return 0;
    int k;
    double m = frexp(largest, &k);  /* largest = m * 2**k, 0.5 <= m < 1 */
    int32_t e = limit_log2 - k + (m == 0.5 ? 1 : 0);
    return e > 127 ? 127 : e;
}

#define GRAM_BLOCK 256  /* templates of a block held as float64, in the L1 cache */

/* G[r, s] (s <= r) += the dot products of rows r and s over one block of width templates, three
 * rows by three at a time (rows: padded to whole threes, GRAM_BLOCK float64 whole numbers
 * each). Every product and partial sum is a whole number below 2**53: exact in any order. */
static void gram_block_portable(const double *rows, int64_t regions, int64_t width, double *G) {
    for (int64_t r = 0; r < regions; r++)
        for (int64_t s = 0; s <= r; s++) {
            double dot = 0.0;
            for (int64_t t = 0; t < width; t++)
                dot += rows[r * GRAM_BLOCK + t] * rows[s * GRAM_BLOCK + t];
            G[r * regions + s] += dot;
        }
}

#if defined(SALIENCE_X86)
__attribute__((target("avx2,fma")))
static void gram_block_avx2(const double *rows, int64_t regions, int64_t width, double *G) {
    int64_t threes = (regions + 2) / 3, whole = width - width % 4;
    for (int64_t i = 0; i < threes; i++)
        for (int64_t j = 0; j <= i; j++) {
            const double *a = rows + 3 * i * GRAM_BLOCK, *b = rows + 3 * j * GRAM_BLOCK;
            __m256d acc[9];
            for (int k = 0; k < 9; k++) acc[k] = _mm256_setzero_pd();
            for (int64_t t = 0; t < whole; t += 4) {
                __m256d a0 = _mm256_loadu_pd(a + t), a1 = _mm256_loadu_pd(a + GRAM_BLOCK + t),
                        a2 = _mm256_loadu_pd(a + 2 * GRAM_BLOCK + t);
                __m256d b0 = _mm256_loadu_pd(b + t), b1 = _mm256_loadu_pd(b + GRAM_BLOCK + t),
                        b2 = _mm256_loadu_pd(b + 2 * GRAM_BLOCK + t);
                acc[0] = _mm256_fmadd_pd(a0, b0, acc[0]);
                acc[1] = _mm256_fmadd_pd(a0, b1, acc[1]);
                acc[2] = _mm256_fmadd_pd(a0, b2, acc[2]);
                acc[3] = _mm256_fmadd_pd(a1, b0, acc[3]);
                acc[4] = _mm256_fmadd_pd(a1, b1, acc[4]);
                acc[5] = _mm256_fmadd_pd(a1, b2, acc[5]);
                acc[6] = _mm256_fmadd_pd(a2, b0, acc[6]);
                acc[7] = _mm256_fmadd_pd(a2, b1, acc[7]);
                acc[8] = _mm256_fmadd_pd(a2, b2, acc[8]);
            }
            for (int x = 0; x < 3; x++)
                for (int y = 0; y < 3; y++) {
                    int64_t r = 3 * i + x, c = 3 * j + y;
                    if (r >= regions || c > r) continue;
                    double lane[4];
                    _mm256_storeu_pd(lane, acc[3 * x + y]);
                    double dot = (lane[0] + lane[1]) + (lane[2] + lane[3]);
                    for (int64_t t = whole; t < width; t++)
                        dot += rows[r * GRAM_BLOCK + t] * rows[c * GRAM_BLOCK + t];
                    G[r * regions + c] += dot;
                }
        }
}
#endif

static void gram_block(const double *rows, int64_t regions, int64_t width, double *G) {
#if defined(SALIENCE_X86)
    static int fma = -1;
    if (fma < 0) fma = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 1 : 0;
    if (fma) { gram_block_avx2(rows, regions, width, G); return; }
#endif
    gram_block_portable(rows, regions, width, G);
}

/* rint(D * count * scale) of one block of templates into region_major and rows (the block as
 * float64, region by region), and S[r] += each row's sum (whole numbers: exact in any order).
 * The block is rounded in D's order into block (its templates x regions floats), then read
 * across; cloned so that rintf is one instruction. */
SALIENCE_CLONES
static void quantise_block_portable(const float *D, const float *counts, float scale,
                                    int64_t templates, int64_t regions, int64_t start,
                                    int64_t width, float *region_major, double *rows,
                                    float *block, double *S) {
    const float *d = D + start * regions;
    for (int64_t t = 0; t < width; t++)
        for (int64_t r = 0; r < regions; r++)
            block[t * regions + r] = rintf((d[t * regions + r] * counts[r]) * scale);
    for (int64_t r = 0; r < regions; r++) {
        float *row = region_major + r * templates + start;
        double *exact = rows + r * GRAM_BLOCK, sum = 0.0;
        for (int64_t t = 0; t < width; t++) {
            row[t] = block[t * regions + r];
            exact[t] = (double)row[t];
            sum += exact[t];
        }
        S[r] += sum;
    }
}

#if defined(SALIENCE_X86)
/* The same, eight templates by eight regions at a time: rounded, transposed in registers. */
__attribute__((target("avx2")))
static void quantise_block_avx2(const float *D, const float *counts, float scale,
                                int64_t templates, int64_t regions, int64_t start, int64_t width,
                                float *region_major, double *rows, float *block, double *S) {
    int64_t whole = width - width % 8, eights = regions - regions % 8;
    const __m256 s = _mm256_set1_ps(scale);
    for (int64_t r0 = 0; r0 < eights; r0 += 8) {
        const __m256 c = _mm256_loadu_ps(counts + r0);
        __m256d sum[8];
        for (int x = 0; x < 8; x++) sum[x] = _mm256_setzero_pd();
        for (int64_t t = 0; t < whole; t += 8) {
            __m256 v[8], u[8], w[8];
            for (int i = 0; i < 8; i++)
                v[i] = _mm256_round_ps(_mm256_mul_ps(_mm256_mul_ps(
                    _mm256_loadu_ps(D + (start + t + i) * regions + r0), c), s),
                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
            for (int i = 0; i < 8; i += 2) {
                u[i] = _mm256_unpacklo_ps(v[i], v[i + 1]);
                u[i + 1] = _mm256_unpackhi_ps(v[i], v[i + 1]);
            }
            for (int i = 0; i < 8; i += 4) {
                w[i] = _mm256_shuffle_ps(u[i], u[i + 2], 0x44);
                w[i + 1] = _mm256_shuffle_ps(u[i], u[i + 2], 0xEE);
                w[i + 2] = _mm256_shuffle_ps(u[i + 1], u[i + 3], 0x44);
                w[i + 3] = _mm256_shuffle_ps(u[i + 1], u[i + 3], 0xEE);
            }
            for (int x = 0; x < 4; x++) {  /* region r0 + x, then r0 + 4 + x */
                __m256 lo = _mm256_permute2f128_ps(w[x], w[x + 4], 0x20);
                __m256 hi = _mm256_permute2f128_ps(w[x], w[x + 4], 0x31);
                for (int half = 0; half < 2; half++) {
                    __m256 out = half ? hi : lo;
                    int64_t r = r0 + x + 4 * half;
                    _mm256_storeu_ps(region_major + r * templates + start + t, out);
                    __m256d a = _mm256_cvtps_pd(_mm256_castps256_ps128(out));
                    __m256d b = _mm256_cvtps_pd(_mm256_extractf128_ps(out, 1));
                    _mm256_storeu_pd(rows + r * GRAM_BLOCK + t, a);
                    _mm256_storeu_pd(rows + r * GRAM_BLOCK + t + 4, b);
                    sum[x + 4 * half] = _mm256_add_pd(sum[x + 4 * half], _mm256_add_pd(a, b));
                }
            }
        }
        for (int x = 0; x < 8; x++) {
            double lane[4];
            _mm256_storeu_pd(lane, sum[x]);
            S[r0 + x] += (lane[0] + lane[1]) + (lane[2] + lane[3]);
        }
    }
    for (int64_t r = 0; r < regions; r++) {  /* the regions and templates left over */
        int64_t from = r < eights ? whole : 0;
        double sum = 0.0;
        for (int64_t t = from; t < width; t++) {
            float q = rintf((D[(start + t) * regions + r] * counts[r]) * scale);
            region_major[r * templates + start + t] = q;
            rows[r * GRAM_BLOCK + t] = (double)q;
            sum += (double)q;
        }
        S[r] += sum;
    }
    (void)block;
}
#endif

static void quantise_block(const float *D, const float *counts, float scale, int64_t templates,
                           int64_t regions, int64_t start, int64_t width, float *region_major,
                           double *rows, float *block, double *S) {
#if defined(SALIENCE_X86)
    static int avx2 = -1;
    if (avx2 < 0) avx2 = __builtin_cpu_supports("avx2") ? 1 : 0;
    if (avx2) {
        quantise_block_avx2(D, counts, scale, templates, regions, start, width, region_major,
                            rows, block, S);
        return;
    }
#endif
    quantise_block_portable(D, counts, scale, templates, regions, start, width, region_major,
                            rows, block, S);
}

/* One training frame's terms: D (templates x regions, finite, >= 0) times counts (pixels per
 * region), scaled by 2**e so that largest (a bound on every template's total) is at most
 * 2**limit_log2, rounded to whole numbers: region_major (regions x templates); S: each region's
 * sum over templates; G: the regions' Gram matrix over templates. With limit_log2 set
 * as the learner sets it, S and G are exact. rows: (ceil(regions / 3) * 3 + regions / 2 + 1) x
 * 256 float64 scratch (the block as float64, then as float32). Returns e. */
int32_t salience_frame_terms(const float *D, const float *counts, int64_t templates,
                             int64_t regions, double largest, int32_t limit_log2,
                             float *region_major, double *S, double *G, double *rows) {
    int32_t e = scale_exponent(largest, limit_log2);
    float scale = ldexpf(1.0f, e);
    for (int64_t r = 0; r < regions; r++) S[r] = 0.0;
    for (int64_t r = 0; r < regions * regions; r++) G[r] = 0.0;
    int64_t padded = (regions + 2) / 3 * 3;
    for (int64_t r = regions; r < padded; r++)
        for (int64_t t = 0; t < GRAM_BLOCK; t++) rows[r * GRAM_BLOCK + t] = 0.0;
    for (int64_t start = 0; start < templates; start += GRAM_BLOCK) {
        int64_t width = templates - start < GRAM_BLOCK ? templates - start : GRAM_BLOCK;
        quantise_block(D, counts, scale, templates, regions, start, width, region_major, rows,
                       (float *)(rows + padded * GRAM_BLOCK), S);
        gram_block(rows, regions, width, G);
    }
    for (int64_t r = 0; r < regions; r++)
        for (int64_t s = r + 1; s < regions; s++) G[r * regions + s] = G[s * regions + r];
    return e;
}

