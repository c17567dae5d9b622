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
 * matrix product; ties go to the first template, as numpy's argmin. */
#include <math.h>
#include <stdint.h>

#if defined(__GNUC__) && defined(__x86_64__)
#define SALIENCE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SALIENCE_CLONES
#endif

#define LANES 8

/* weighted: regions x templates (row r = region r's differences to every template);
 * care: conditions x words bits (bit r = region r used); best, best_sum: per condition. */
SALIENCE_CLONES
void salience_best_templates(const double *weighted, int64_t templates, int64_t regions,
                             const uint64_t *care, int64_t conditions, int64_t words,
                             int64_t *best, double *best_sum) {
    int64_t used[256];
    for (int64_t i = 0; i < conditions; i++) {
        int64_t count = 0;
        for (int64_t r = 0; r < regions && r < 256; r++)
            if ((care[i * words + (r >> 6)] >> (r & 63)) & 1) used[count++] = r;
        double lane_min[LANES], sums[LANES];
        int64_t lane_arg[LANES];
        for (int l = 0; l < LANES; l++) { lane_min[l] = INFINITY; lane_arg[l] = -1; }
        int64_t t = 0;
        for (; t + LANES <= templates; t += LANES) {
            for (int l = 0; l < LANES; l++) sums[l] = 0.0;
            for (int64_t k = 0; k < count; k++) {
                const double *w = weighted + used[k] * templates + t;
                for (int l = 0; l < LANES; l++) sums[l] += w[l];
            }
            for (int l = 0; l < LANES; l++)
                if (sums[l] < lane_min[l]) { lane_min[l] = sums[l]; lane_arg[l] = t + l; }
        }
        double minimum = INFINITY;
        int64_t arg = -1;
        for (int l = 0; l < LANES; l++)
            if (lane_arg[l] >= 0 && (lane_min[l] < minimum || (lane_min[l] == minimum && lane_arg[l] < arg))) {
                minimum = lane_min[l];
                arg = lane_arg[l];
            }
        for (; t < templates; t++) {
            double sum = 0.0;
            for (int64_t k = 0; k < count; k++) sum += weighted[used[k] * templates + t];
            if (sum < minimum) { minimum = sum; arg = t; }
        }
        best[i] = arg < 0 ? 0 : arg;
        best_sum[i] = minimum;
    }
}
