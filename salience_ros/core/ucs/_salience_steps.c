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

/* The salience learner's frame steps (salience.SalienceLearner): each condition's match decision
 * (_evaluate, on salience_best_templates of _matching.c) from the frame's terms (_frame_terms.c);
 * the regions' contributions (_contributions); and a whole training frame in one call (train).
 * Whole numbers below 2**24 (sums) and 2**53 (S, G, c.S, c.G.c) are exact in
 * any order; the rest rounds once an operation, in the order of the numpy twins, so both agree
 * to the bit. Part of the ucs kernels' shared object. */
#include <math.h>
#include <stdint.h>

#include "../_simd.h"
#include "_population.h"

int32_t salience_best_templates(const float *region_major, int64_t templates, int64_t regions,
                                const uint64_t *care, int64_t conditions, int64_t words,
                                float *tables, int64_t *best, double *best_sum);

int32_t salience_frame_terms(const float *D, const float *counts, int64_t templates,
                             int64_t regions, double largest, int32_t limit_log2,
                             float *region_major, double *S, double *G, double *rows);

/* The regions of condition bits (at most 64 of them); returns how many. */
static int regions_of(const uint64_t *care, int64_t regions, int *list) {
    int k = 0;
    for (int64_t r = 0; r < regions && r < 64; r++)
        if ((care[r >> 6] >> (r & 63)) & 1) list[k++] = (int)r;
    return k;
}

/* The mean and standard deviation over the templates of a condition whose c.S is cs and c.G.c
 * is cgc: mean = c.S / templates, var = c.G.c / templates - mean * mean, at least 1 (a unit of
 * the rounded sums). */
static double moments(double cs, double cgc, int64_t templates, double *std) {
    double mean = cs / (double)templates, var = cgc / (double)templates - mean * mean;
    *std = sqrt(var > 1.0 ? var : 1.0);
    return mean;
}

/* A condition's mean and standard deviation (moments) from its regions. c.G.c is its diagonal
 * plus twice the upper triangle (G is symmetric), in two running sums: exact. */
static double mean_and_std(const int *list, int k, int64_t regions, int64_t templates,
                           const double *S, const double *G, double *std) {
    double cs = 0.0, diagonal = 0.0, upper[2] = {0.0, 0.0};
    for (int x = 0; x < k; x++) {
        const double *g = G + list[x] * regions;
        cs += S[list[x]];
        diagonal += g[list[x]];
        for (int y = x + 1; y < k; y++) upper[y & 1] += g[list[y]];
    }
    return moments(cs, diagonal + 2.0 * (upper[0] + upper[1]), templates, std);
}

/* The separation (mean - least) / std of a condition whose c.S is cs and c.G.c is cgc. */
static double separation(double cs, double cgc, double least, int64_t templates) {
    double std, mean = moments(cs, cgc, templates, &std);
    return (mean - least) / std;
}

/* gain[i, r]: the separation (mean - least correct sum) / std of rule i with region r, less
 * that of rule i without it; 0 when rule i without r has no region. correct: the indices of
 * the frame's correct templates. A variant's c.S, c.G.c and correct sums are the rule's plus or
 * less region r's terms: whole numbers whose partial sums all lie between 0 and the whole, so
 * exact, as the direct sums of the twin (SalienceLearner._contributions). */
int32_t salience_contributions(const float *region_major, int64_t templates, int64_t regions,
                               const int64_t *correct, int64_t correct_count,
                               const uint64_t *care, int64_t rules, int64_t words,
                               const double *S, const double *G, double *gain) {
    if (regions > 64) return -1;
    uint64_t all = regions == 64 ? ~(uint64_t)0 : (((uint64_t)1 << regions) - 1);
    for (int64_t i = 0; i < rules; i++) {
        uint64_t bits = care[i * words] & all;
        int list[64], k = regions_of(&bits, regions, list);
        double cs = 0.0, cgc = 0.0, cross[64];  /* cross[r]: the sum of G[r, s], s in the rule */
        double least_with[64], least_without[64];
        for (int64_t r = 0; r < regions; r++) {
            cross[r] = 0.0;
            for (int x = 0; x < k; x++) cross[r] += G[r * regions + list[x]];
            least_with[r] = least_without[r] = INFINITY;
        }
        for (int x = 0; x < k; x++) { cs += S[list[x]]; cgc += cross[list[x]]; }
        for (int64_t j = 0; j < correct_count; j++) {
            float sum = 0.0f;
            for (int x = 0; x < k; x++) sum += region_major[list[x] * templates + correct[j]];
            for (int64_t r = 0; r < regions; r++) {
                float d = region_major[r * templates + correct[j]];
                int in = (int)((bits >> r) & 1);
                double with = (double)(in ? sum : sum + d), without = (double)(in ? sum - d : sum);
                least_with[r] = with < least_with[r] ? with : least_with[r];
                least_without[r] = without < least_without[r] ? without : least_without[r];
            }
        }
        for (int64_t r = 0; r < regions; r++) {
            int in = (int)((bits >> r) & 1);
            double g = G[r * regions + r];
            if (k - in == 0) { gain[i * regions + r] = 0.0; continue; }
            double cs_with = in ? cs : cs + S[r], cs_without = in ? cs - S[r] : cs;
            double cgc_with = in ? cgc : (cgc + g) + 2.0 * cross[r];
            double cgc_without = in ? (cgc - g) - 2.0 * (cross[r] - g) : cgc;
            gain[i * regions + r] =
                separation(cs_with, cgc_with, least_with[r], templates)
                - separation(cs_without, cgc_without, least_without[r], templates);
        }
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

/* One training frame's buffers and settings, mirrored by _binding.SalienceFrame: what
 * salience_train_frame reads, writes and leaves for the learner (exponent, match_count,
 * rule_count, then the frame's terms, [M] and the rules' weights and gains). */
typedef struct {
    const float *counts;
    float *region_major, *tables;
    double *S, *G, *rows, *best_sum, *weights, *gain;
    int64_t *best, *match_rows, *correct_index, *rules;
    uint8_t *matches, *match_flags;
    uint64_t *rule_care;   /* contribution_rules x words */
    const uint64_t *zero;  /* the learner's input bits (none set) */
    int64_t regions;
    int32_t mode;
    double threshold;
    int64_t min_match_set, contribution_rules;
    int64_t exponent, match_count, rule_count;
} SalienceFrame;

/* SalienceLearner.train for one frame (D: templates x regions, checked; correct: 0/1 per
 * template): its terms, every classifier's match decision, and, when [M] holds at least
 * min_match_set classifiers (and one), the contributions of the fittest contribution_rules of [C]
 * (fitness down, earlier rows first on ties; measured only when the frame has correct and wrong
 * templates) and the UCS step. Returns 1 when learned; 0 when [M] is too small (nothing
 * changed: the learner covers, from f's terms and [M]); -1 on bad sizes or a short stream. */
int32_t salience_train_frame(Population *p, SalienceFrame *f, const float *D,
                             const uint8_t *correct, int64_t templates, double largest,
                             int32_t limit_log2) {
    int64_t size = p->counters[SIZE], regions = f->regions, words = p->words;
    f->rule_count = 0;
    f->exponent = salience_frame_terms(D, f->counts, templates, regions, largest, limit_log2,
                                       f->region_major, f->S, f->G, f->rows);
    if (salience_evaluate(f->region_major, templates, regions, p->care, size, words, f->S,
                          f->G, f->counts, ldexp(1.0, (int)f->exponent), f->mode, f->threshold,
                          f->tables, f->best, f->best_sum, f->matches) != 0)
        return -1;
    int64_t n = 0, in_correct = 0, correct_count = 0;
    for (int64_t i = 0; i < size; i++)
        if (f->matches[i]) {
            f->match_rows[n] = i;
            f->match_flags[n] = correct[f->best[i]] ? 1 : 0;
            in_correct += f->match_flags[n++];
        }
    f->match_count = n;
    if (n < f->min_match_set || n == 0) return 0;
    if (in_correct)
        for (int64_t t = 0; t < templates; t++)
            if (correct[t]) f->correct_index[correct_count++] = t;
    if (correct_count > 0 && correct_count < templates) {  /* in_correct: correct_count > 0 */
        int64_t k = 0, limit = f->contribution_rules;
        for (int64_t j = 0; j < n; j++) {  /* insertion into the fittest so far (k <= limit) */
            if (!f->match_flags[j]) continue;
            int64_t rule = f->match_rows[j], at = k;
            double fitness = p->stats[rule * NSTAT + FIT];
            while (at > 0 && f->weights[at - 1] < fitness) at--;
            if (at >= limit) continue;
            for (int64_t m = (k < limit ? k : limit - 1); m > at; m--) {
                f->rules[m] = f->rules[m - 1];
                f->weights[m] = f->weights[m - 1];
            }
            f->rules[at] = rule;
            f->weights[at] = fitness;
            if (k < limit) k++;
        }
        for (int64_t m = 0; m < k; m++)
            for (int64_t w = 0; w < words; w++)
                f->rule_care[m * words + w] = p->care[f->rules[m] * words + w];
        if (salience_contributions(f->region_major, templates, regions, f->correct_index,
                                   correct_count, f->rule_care, k, words, f->S, f->G,
                                   f->gain) != 0)
            return -1;
        f->rule_count = k;
    }
    return salience_ucs_learn(p, f->match_rows, f->match_flags, n, f->zero) ? 1 : -1;
}
