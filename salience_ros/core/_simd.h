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

/* What the C kernels of salience_ros.core share: on x86-64 with GCC or Clang, the AVX2
 * intrinsics, SALIENCE_X86, and SALIENCE_CLONES (a function built for AVX2 and for any x86-64,
 * chosen when the library loads); elsewhere, or built with -DSALIENCE_PORTABLE (the plain C
 * paths every other processor runs, testable here), SALIENCE_CLONES is empty. */
#ifndef SALIENCE_SIMD_H
#define SALIENCE_SIMD_H

#if defined(__GNUC__) && defined(__x86_64__) && !defined(SALIENCE_PORTABLE)
#include <immintrin.h>
#define SALIENCE_X86 1
#define SALIENCE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SALIENCE_CLONES
#endif

#endif
