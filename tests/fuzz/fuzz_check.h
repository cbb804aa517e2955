#pragma once
// Shared by the fuzz targets of tests/fuzz: a property that must hold for every input. A
// violation prints what failed and aborts, which libFuzzer records as a crash (and saves the
// input) and which fails the replay test of the normal build.

#include <cstdio>
#include <cstdlib>

/// Aborts with `message` (printf format) unless `condition` holds.
#define VFKIT_FUZZ_CHECK(condition, ...)                                                          \
  do {                                                                                            \
    if (!(condition)) {                                                                           \
      std::fprintf(stderr, "fuzz check failed at %s:%d: %s\n  ", __FILE__, __LINE__, #condition); \
      std::fprintf(stderr, __VA_ARGS__);                                                          \
      std::fprintf(stderr, "\n");                                                                 \
      std::fflush(stderr);                                                                        \
      std::abort();                                                                               \
    }                                                                                             \
  } while (false)
