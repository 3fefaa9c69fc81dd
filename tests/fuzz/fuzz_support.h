#pragma once
// Shared by the libFuzzer targets: a fuzz finding is an abort (libFuzzer reports it with the input).

#include <cstdio>
#include <cstdlib>

// A property the target checks beyond "no crash, no sanitizer report".
#define FUZZ_CHECK(condition)                                                                  \
  do {                                                                                         \
    if (!(condition)) {                                                                        \
      std::fprintf(stderr, "fuzz check failed: %s (%s:%d)\n", #condition, __FILE__, __LINE__); \
      std::abort();                                                                            \
    }                                                                                          \
  } while (false)
