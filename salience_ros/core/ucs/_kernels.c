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

/* Fused UCS iterations, loaded with ctypes by salience_ros.core.ucs._binding. Each step does
 * what its numpy twin in population.py / classifier.py does, in the same order and with the same
 * floating-point operations (sums left to right, libm pow, the same tournament table), drawing
 * the same uniforms from the same stream: test/unit/core/test_ucs_kernels.py checks that both
 * leave identical populations. No Python API is used; the module init at the end only lets the
 * shared object be built as an ordinary setuptools extension.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "_population.h"

static inline double draw(Population *p) { return p->uniforms[p->uniform_pos++]; }
static inline double *row(Population *p, int64_t i) { return p->stats + i * NSTAT; }

static inline int64_t popcount_row(const uint64_t *bits, int64_t words) {
    int64_t count = 0;
    for (int64_t w = 0; w < words; w++) count += __builtin_popcountll(bits[w]);
    return count;
}

static inline int matches(const uint64_t *care, const uint64_t *value, const uint64_t *x,
                          int64_t words) {
    for (int64_t w = 0; w < words; w++)
        if ((value[w] ^ x[w]) & care[w]) return 0;
    return 1;
}

static int64_t add(Population *p, const uint64_t *care, const uint64_t *value, int64_t klass) {
    int64_t i = p->counters[SIZE], words = p->words;
    memcpy(p->care + i * words, care, (size_t)words * sizeof(uint64_t));
    memcpy(p->value + i * words, value, (size_t)words * sizeof(uint64_t));
    p->klass[i] = klass;
    double *s = row(p, i);
    memset(s, 0, NSTAT * sizeof(double));
    s[ACC] = 1.0;
    s[FIT] = p->real[F_INIT];
    s[NUM] = 1.0;
    s[CS] = 1.0;
    s[TS] = (double)p->counters[ITERATIONS];
    p->counters[SIZE]++;
    p->counters[MICRO]++;
    return i;
}

static void copy_classifier(Population *p, int64_t to, int64_t from) {
    int64_t words = p->words;
    memcpy(p->care + to * words, p->care + from * words, (size_t)words * sizeof(uint64_t));
    memcpy(p->value + to * words, p->value + from * words, (size_t)words * sizeof(uint64_t));
    p->klass[to] = p->klass[from];
    memcpy(row(p, to), row(p, from), NSTAT * sizeof(double));
}

/* Remove one classifier: the last takes its place. */
static void remove_one(Population *p, int64_t i) {
    int64_t last = p->counters[SIZE] - 1;
    if (i != last) copy_classifier(p, i, last);
    p->counters[SIZE] = last;
}

/* Remove the flagged classifiers, keeping the others' order. */
static void remove_flagged(Population *p, uint8_t *flags) {
    int64_t n = 0, size = p->counters[SIZE];
    for (int64_t i = 0; i < size; i++) {
        if (flags[i]) flags[i] = 0;
        else if (n++ != i) copy_classifier(p, n - 1, i);
    }
    p->counters[SIZE] = n;
}

/* Experience, accuracy (eq. 3), shared fitness (eq. 4-6) and cs of [M]; [C]'s rows out. */
static int64_t update(Population *p, const int64_t *match, const uint8_t *in_correct, int64_t n) {
    const double *r = p->real;
    double *kappa = p->scratch, total = 0.0, correct_size = 0.0;
    int64_t count = 0;
    for (int64_t j = 0; j < n; j++) {
        double *s = row(p, match[j]);
        s[EXP] += 1.0;
        s[CORRECT] += in_correct[j] ? 1.0 : 0.0;
        double accuracy = s[CORRECT] / s[EXP];
        s[ACC] = accuracy;
        double k = 0.0;
        if (in_correct[j]) {
            k = accuracy > r[ACC0] ? 1.0 : pow(accuracy / r[ACC0], r[NU]);
            k *= s[NUM];
            total += k;
            correct_size += s[NUM];
            p->correct_rows[count++] = match[j];
        }
        kappa[j] = k;
    }
    for (int64_t j = 0; j < n; j++) {
        double *s = row(p, match[j]), k = kappa[j];
        if (total > 0.0) k /= total;
        s[FIT] += r[BETA] * (k - s[FIT]);
        if (in_correct[j]) {
            double rate = r[BETA];
            if (p->flag[MAM]) rate = fmax(r[BETA], 1.0 / s[EXP]);
            s[CS] += rate * (correct_size - s[CS]);
        }
    }
    return count;
}

static inline int could_subsume(Population *p, int64_t i) {
    const double *s = row(p, i);
    return s[EXP] > p->real[THETA_SUB] && s[ACC] > p->real[ACC0];
}

/* care/value (of class klass) is more specific than classifier `general` and inside it. */
static int more_specific(Population *p, int64_t general, const uint64_t *care,
                         const uint64_t *value, int64_t klass) {
    int64_t words = p->words;
    const uint64_t *gc = p->care + general * words, *gv = p->value + general * words;
    int differs = 0;
    if (p->klass[general] != klass) return 0;
    for (int64_t w = 0; w < words; w++) {
        if (gc[w] & ~care[w]) return 0;
        if ((gv[w] ^ value[w]) & gc[w]) return 0;
        differs |= gc[w] != care[w];
    }
    return differs;
}

/* Correct-set subsumption; 1 when classifiers were merged (rows moved). */
static int set_subsumption(Population *p, const int64_t *rows, int64_t n) {
    int64_t subsumer = -1, generality = 0, words = p->words;
    for (int64_t j = 0; j < n; j++) {
        if (!could_subsume(p, rows[j])) continue;
        int64_t g = popcount_row(p->care + rows[j] * words, words);
        if (subsumer < 0 || g < generality) { subsumer = rows[j]; generality = g; }
    }
    if (subsumer < 0 || n < 2) return 0;
    double moved = 0.0;
    int64_t count = 0;
    for (int64_t j = 0; j < n; j++) {
        int64_t other = rows[j];
        if (other == subsumer) continue;
        if (more_specific(p, subsumer, p->care + other * words, p->value + other * words,
                          p->klass[other])) {
            p->gone[other] = 1;
            moved += row(p, other)[NUM];
            count++;
        }
    }
    if (!count) return 0;
    row(p, subsumer)[NUM] += moved;
    remove_flagged(p, p->gone);
    return 1;
}

/* Tournament: each micro-classifier enters with probability tau; the fittest entrant wins. */
static int64_t select_parent(Population *p, const int64_t *rows, int64_t n) {
    int64_t best = -1;
    double best_fitness = 0.0;
    for (int64_t j = 0; j < n; j++) {
        const double *s = row(p, rows[j]);
        if (draw(p) < p->entry[(int64_t)s[NUM]] && (best < 0 || s[FIT] > best_fitness)) {
            best = rows[j];
            best_fitness = s[FIT];
        }
    }
    if (best < 0) best = rows[(int64_t)(draw(p) * (double)n)];
    return best;
}

static void insert_child(Population *p, const uint64_t *care, const uint64_t *value,
                         int64_t klass, int64_t a, int64_t b) {
    int64_t words = p->words, size = p->counters[SIZE];
    if (p->flag[GA_SUBSUMPTION]) {
        int64_t parents[2] = {a, b};
        for (int k = 0; k < 2; k++)
            if (could_subsume(p, parents[k]) && more_specific(p, parents[k], care, value, klass)) {
                row(p, parents[k])[NUM] += 1.0;
                p->counters[MICRO]++;
                return;
            }
    }
    for (int64_t i = 0; i < size; i++) {
        if (p->klass[i] != klass) continue;
        if (memcmp(p->care + i * words, care, (size_t)words * sizeof(uint64_t))) continue;
        if (memcmp(p->value + i * words, value, (size_t)words * sizeof(uint64_t))) continue;
        row(p, i)[NUM] += 1.0;
        p->counters[MICRO]++;
        return;
    }
    add(p, care, value, klass);
}

static void genetic_algorithm(Population *p, const int64_t *rows, int64_t n, const uint64_t *x) {
    const double *r = p->real;
    int64_t words = p->words, bits = p->n_bits;
    int64_t a = select_parent(p, rows, n), b = select_parent(p, rows, n);
    uint64_t *care = p->child, *value = p->child + 2 * words;
    memcpy(care, p->care + a * words, (size_t)words * sizeof(uint64_t));
    memcpy(care + words, p->care + b * words, (size_t)words * sizeof(uint64_t));
    memcpy(value, p->value + a * words, (size_t)words * sizeof(uint64_t));
    memcpy(value + words, p->value + b * words, (size_t)words * sizeof(uint64_t));
    int64_t klass[2] = {p->klass[a], p->klass[b]};
    if (draw(p) < r[CHI]) {
        if (p->flag[TWO_POINT]) {
            int64_t i = (int64_t)(draw(p) * (double)(bits + 1));
            int64_t j = (int64_t)(draw(p) * (double)(bits + 1));
            if (j < i) { int64_t t = i; i = j; j = t; }
            for (int64_t w = 0; w < words; w++) {
                uint64_t segment = p->prefix[j * words + w] & ~p->prefix[i * words + w];
                uint64_t swap_care = (care[w] ^ care[words + w]) & segment;
                uint64_t swap_value = (value[w] ^ value[words + w]) & segment;
                care[w] ^= swap_care; care[words + w] ^= swap_care;
                value[w] ^= swap_value; value[words + w] ^= swap_value;
            }
        } else {
            for (int64_t bit = 0; bit < bits; bit++) {
                if (!(draw(p) < 0.5)) continue;
                int64_t w = bit >> 6;
                uint64_t m = (uint64_t)1 << (bit & 63);
                uint64_t swap_care = (care[w] ^ care[words + w]) & m;
                uint64_t swap_value = (value[w] ^ value[words + w]) & m;
                care[w] ^= swap_care; care[words + w] ^= swap_care;
                value[w] ^= swap_value; value[words + w] ^= swap_value;
            }
        }
    }
    for (int k = 0; k < 2; k++) {  /* niche mutation */
        uint64_t *c = care + k * words, *v = value + k * words;
        for (int64_t bit = 0; bit < bits; bit++) {
            if (!(draw(p) < r[MU])) continue;
            int64_t w = bit >> 6;
            uint64_t m = (uint64_t)1 << (bit & 63);
            c[w] ^= m;
            v[w] = (v[w] & ~m) | (x[w] & m & c[w]);
        }
        for (int64_t w = 0; w < words; w++) v[w] &= c[w];
    }
    if (p->flag[MUTATE_CLASS] && p->n_classes > 1)
        for (int k = 0; k < 2; k++)
            if (draw(p) < r[MU])
                klass[k] = (klass[k] + 1 + (int64_t)(draw(p) * (double)(p->n_classes - 1))) %
                           p->n_classes;
    if (p->flag[REPAIR])  /* the salience learner: no values, at least one region */
        for (int k = 0; k < 2; k++) {
            memset(value + k * words, 0, (size_t)words * sizeof(uint64_t));
            if (popcount_row(care + k * words, words) == 0) {
                int64_t bit = (int64_t)(draw(p) * (double)bits);
                care[k * words + (bit >> 6)] = (uint64_t)1 << (bit & 63);
            }
        }
    for (int k = 0; k < 2; k++) insert_child(p, care + k * words, value + k * words, klass[k], a, b);
}

static void ga_if_due(Population *p, const int64_t *rows, int64_t n, const uint64_t *x) {
    double stamps = 0.0, numerosity = 0.0, now = (double)p->counters[ITERATIONS];
    for (int64_t j = 0; j < n; j++) {
        const double *s = row(p, rows[j]);
        stamps += s[TS] * s[NUM];
        numerosity += s[NUM];
    }
    if (now - stamps / numerosity <= p->real[THETA_GA]) return;
    for (int64_t j = 0; j < n; j++) row(p, rows[j])[TS] = now;
    genetic_algorithm(p, rows, n, x);
}

static void delete_excess(Population *p) {
    const double *r = p->real;
    double *vote = p->scratch;
    while (p->counters[MICRO] > p->limit) {
        int64_t size = p->counters[SIZE];
        double fitness = 0.0, total = 0.0;
        for (int64_t i = 0; i < size; i++) fitness += row(p, i)[FIT];
        double mean = fitness / (double)p->counters[MICRO], floor = r[DELTA] * mean;
        for (int64_t i = 0; i < size; i++) {
            const double *s = row(p, i);
            double per_micro = s[FIT] / s[NUM], v = s[CS] * s[NUM];
            if (s[EXP] > r[THETA_DEL] && per_micro < floor) v *= mean / fmax(per_micro, 1e-300);
            total += v;
            vote[i] = total;
        }
        double target = draw(p) * total;
        int64_t pick = 0;
        while (pick < size && !(vote[pick] > target)) pick++;
        if (pick > size - 1) pick = size - 1;
        p->counters[MICRO]--;
        if (row(p, pick)[NUM] > 1.0) row(p, pick)[NUM] -= 1.0;
        else remove_one(p, pick);
    }
}

/* Uniforms one iteration can draw at most (covering, two tournaments, GA, deletions). */
int64_t salience_ucs_uniform_bound(int64_t n_bits, int64_t capacity) { return 4 * n_bits + 2 * capacity + 16; }

/* Update, subsume, GA and delete for one instance whose [M] (match, in_correct) is known.
 * `label` >= 0: after a correct-set merge [C] is matched again with x (UCS); < 0: no GA then
 * (the salience learner). */
static void learn(Population *p, const int64_t *match, const uint8_t *in_correct, int64_t n,
                  const uint64_t *x, int64_t label) {
    p->counters[ITERATIONS]++;
    int64_t count = update(p, match, in_correct, n);
    if (count) {
        if (p->flag[SET_SUBSUMPTION] && set_subsumption(p, p->correct_rows, count)) {
            count = 0;
            if (label >= 0) {
                int64_t size = p->counters[SIZE], words = p->words;
                for (int64_t i = 0; i < size; i++)
                    if (p->klass[i] == label &&
                        matches(p->care + i * words, p->value + i * words, x, words))
                        p->correct_rows[count++] = i;
            }
        }
        if (count) ga_if_due(p, p->correct_rows, count, x);
    }
    delete_excess(p);
}

/* The salience learner's step (population.ClassifierPopulation._learn); 0 if the stream is
 * too short for it (nothing done). */
int32_t salience_ucs_learn(Population *p, const int64_t *match, const uint8_t *in_correct,
                           int64_t n, const uint64_t *x) {
    if (p->uniform_count - p->uniform_pos < salience_ucs_uniform_bound(p->n_bits, p->capacity))
        return 0;
    learn(p, match, in_correct, n, x, -1);
    return 1;
}

/* UCS explore iterations on inputs[picks[k]] (classifier.UCS._train_packed), k = 0, 1, ...,
 * while the stream lasts; returns how many were done. */
int64_t salience_ucs_fit(Population *p, const uint64_t *inputs, const int64_t *labels,
                         const int64_t *picks, int64_t count, int64_t *label_counts) {
    int64_t words = p->words, bits = p->n_bits;
    int64_t bound = salience_ucs_uniform_bound(bits, p->capacity);
    uint64_t *care = p->child, *value = p->child + words;
    for (int64_t k = 0; k < count; k++) {
        if (p->uniform_count - p->uniform_pos < bound) return k;
        const uint64_t *x = inputs + picks[k] * words;
        int64_t label = labels[picks[k]], n = 0, size = p->counters[SIZE], any = 0;
        label_counts[label]++;
        for (int64_t i = 0; i < size; i++) {
            if (!matches(p->care + i * words, p->value + i * words, x, words)) continue;
            p->rows[n] = i;
            p->in_correct[n] = p->klass[i] == label;
            any |= p->in_correct[n];
            n++;
        }
        if (!any) {  /* covering */
            memset(care, 0, (size_t)words * sizeof(uint64_t));
            for (int64_t bit = 0; bit < bits; bit++)
                if (draw(p) >= p->real[P_HASH]) care[bit >> 6] |= (uint64_t)1 << (bit & 63);
            for (int64_t w = 0; w < words; w++) value[w] = x[w] & care[w];
            p->rows[n] = add(p, care, value, label);
            p->in_correct[n++] = 1;
        }
        learn(p, p->rows, p->in_correct, n, x, label);
    }
    return count;
}

#ifdef SALIENCE_PYTHON_MODULE
#include <Python.h>
static struct PyModuleDef salience_ucs_module = {PyModuleDef_HEAD_INIT, "_kernels",
    "C kernels of salience_ros.core.ucs (called through ctypes).", -1, NULL};
PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&salience_ucs_module); }
#endif
