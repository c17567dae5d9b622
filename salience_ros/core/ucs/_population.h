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

/* The population record the UCS kernels share (_kernels.c, _salience_steps.c). */
#ifndef SALIENCE_UCS_POPULATION_H
#define SALIENCE_UCS_POPULATION_H

#include <stdint.h>

enum { EXP, CORRECT, ACC, FIT, NUM, CS, TS, NSTAT };
enum { SIZE, MICRO, ITERATIONS };
enum { ACC0, NU, BETA, THETA_GA, CHI, MU, THETA_SUB, THETA_DEL, DELTA, P_HASH, F_INIT };
enum { TWO_POINT, MUTATE_CLASS, GA_SUBSUMPTION, SET_SUBSUMPTION, MAM, REPAIR };

/* The population and everything a step needs; mirrored by _binding.Population. */
typedef struct {
    uint64_t *care, *value;   /* capacity x words */
    int64_t *klass;           /* capacity */
    double *stats;            /* capacity x NSTAT */
    int64_t *counters;        /* size, micro, iterations */
    int64_t capacity, words, n_bits, n_classes, limit;
    const double *real;       /* ACC0 .. F_INIT */
    const int64_t *flag;      /* TWO_POINT .. REPAIR */
    const double *entry;      /* tournament entry probability by numerosity, capacity + 1 */
    const uint64_t *prefix;   /* (n_bits + 1) x words: bits [0, k) */
    const double *uniforms;   /* the stream, read from uniform_pos */
    int64_t uniform_count, uniform_pos;
    int64_t *rows, *correct_rows; /* scratch, capacity each */
    uint8_t *in_correct, *gone;   /* scratch, capacity each */
    double *scratch;              /* capacity */
    uint64_t *child;              /* 4 x words: care 0, care 1, value 0, value 1 */
} Population;

/* The salience learner's UCS step (_kernels.c); 0 if the stream is too short (nothing done). */
int32_t salience_ucs_learn(Population *p, const int64_t *match, const uint8_t *in_correct,
                           int64_t n, const uint64_t *x);

#endif
