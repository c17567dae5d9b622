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

/* The salience learner's frame steps (salience.SalienceLearner): a frame's rounded region sums,
 * their sums S and Gram matrix G over the templates (_frame_terms); each condition's match
 * decision (_evaluate, on salience_best_templates of _matching.c); the regions' contributions
 * (_contributions). Whole numbers below 2**24 (sums) and 2**53 (S, G, c.S, c.G.c) are exact in
 * any order; the rest rounds once an operation, in the order of the numpy twins, so both agree
 * to the bit. Part of the ucs kernels' shared object. */
#include <math.h>
#include <stdint.h>

#include "../_simd.h"

int32_t salience_best_templates(const float *region_major, int64_t templates, int64_t regions,
                                const uint64_t *care, int64_t conditions, int64_t words,
                                float *tables, int64_t *best, double *best_sum);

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
 * float64, region by region), and S[r] += each row's sum. The block is rounded in D's order
 * into block (its templates x regions floats), then read across; cloned so that rintf is one
 * instruction. */
SALIENCE_CLONES
static void quantise_block(const float *D, const float *counts, float scale, int64_t templates,
                           int64_t regions, int64_t start, int64_t width, float *region_major,
                           double *rows, float *block, double *S) {
    const float *d = D + start * regions;
    for (int64_t t = 0; t < width; t++)
        for (int64_t r = 0; r < regions; r++)
            block[t * regions + r] = rintf((d[t * regions + r] * counts[r]) * scale);
    for (int64_t r = 0; r < regions; r++) {
        float *row = region_major + r * templates + start;
        double *exact = rows + r * GRAM_BLOCK, lane[8] = {0.0};
        for (int64_t t = 0; t < width; t++) {
            row[t] = block[t * regions + r];
            exact[t] = (double)row[t];
        }
        int64_t t = 0;
        for (; t + 8 <= width; t += 8)
            for (int l = 0; l < 8; l++) lane[l] += exact[t + l];
        for (; t < width; t++) lane[0] += exact[t];
        S[r] += ((lane[0] + lane[1]) + (lane[2] + lane[3]))
                + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
    }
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

/* The regions of condition bits (at most 64 of them); returns how many. */
static int regions_of(const uint64_t *care, int64_t regions, int *list) {
    int k = 0;
    for (int64_t r = 0; r < regions && r < 64; r++)
        if ((care[r >> 6] >> (r & 63)) & 1) list[k++] = (int)r;
    return k;
}

/* A condition's mean and standard deviation over the templates: mean = c.S / templates,
 * var = c.G.c / templates - mean * mean, at least 1 (a unit of the rounded sums). */
static double mean_and_std(const int *list, int k, int64_t regions, int64_t templates,
                           const double *S, const double *G, double *std) {
    double cs = 0.0, cgc = 0.0;
    for (int x = 0; x < k; x++) {
        cs += S[list[x]];
        for (int y = 0; y < k; y++) cgc += G[list[x] * regions + list[y]];
    }
    double mean = cs / (double)templates, var = cgc / (double)templates - mean * mean;
    *std = sqrt(var > 1.0 ? var : 1.0);
    return mean;
}

/* gain[i, r]: the separation (mean - least correct sum) / std of rule i with region r, less
 * that of rule i without it; 0 when rule i without r has no region. correct: the indices of
 * the frame's correct templates. SalienceLearner._contributions is the twin. */
int32_t salience_contributions(const float *region_major, int64_t templates, int64_t regions,
                               const int64_t *correct, int64_t correct_count,
                               const uint64_t *care, int64_t rules, int64_t words,
                               const double *S, const double *G, double *gain) {
    if (regions > 64) return -1;
    for (int64_t i = 0; i < rules; i++)
        for (int64_t r = 0; r < regions; r++) {
            double score[2];
            for (int variant = 0; variant < 2; variant++) {
                uint64_t bits = care[i * words] | ((uint64_t)1 << r);
                if (variant) bits &= ~((uint64_t)1 << r);
                int list[64], k = regions_of(&bits, regions, list);
                if (k == 0) { score[0] = score[1] = 0.0; break; }
                double std, mean = mean_and_std(list, k, regions, templates, S, G, &std);
                double least = INFINITY;
                for (int64_t j = 0; j < correct_count; j++) {
                    float sum = 0.0f;
                    for (int x = 0; x < k; x++)
                        sum += region_major[list[x] * templates + correct[j]];
                    least = (double)sum < least ? (double)sum : least;
                }
                score[variant] = (mean - least) / std;
            }
            gain[i * regions + r] = score[0] - score[1];
        }
    return 0;
}

/* Each condition's best template and sum (salience_best_templates), then whether it matches:
 * mode 0 "zscore": mean - best >= threshold * std, mode 1 "relative": best <= threshold * mean,
 * mode 2 "absolute": best <= threshold * pixels * scale; a condition of no region never matches.
 * mean = c.S / templates, var = c.G.c / templates - mean * mean (at least 1: a unit of the
 * rounded sums); all of them exact or rounded once, as SalienceLearner._evaluate. Returns as
 * salience_best_templates. */
int32_t salience_evaluate(const float *region_major, int64_t templates, int64_t regions,
                          const uint64_t *care, int64_t conditions, int64_t words,
                          const double *S, const double *G, const float *counts, double scale,
                          int32_t mode, double threshold, float *tables, int64_t *best,
                          double *best_sum, uint8_t *matches) {
    int32_t status = salience_best_templates(region_major, templates, regions, care, conditions,
                                             words, tables, best, best_sum);
    if (status != 0) return status;
    for (int64_t i = 0; i < conditions; i++) {
        int list[64], k = regions_of(care + i * words, regions, list);
        double pixels = 0.0, std;
        for (int x = 0; x < k; x++) pixels += (double)counts[list[x]];
        double mean = mean_and_std(list, k, regions, templates, S, G, &std);
        int match;
        if (mode == 0) {
            match = (mean - best_sum[i]) >= threshold * std;
        } else if (mode == 1) {
            match = best_sum[i] <= threshold * mean;
        } else {
            match = best_sum[i] <= (threshold * pixels) * scale;
        }
        matches[i] = (uint8_t)(match && pixels > 0.0);
    }
    return 0;
}
