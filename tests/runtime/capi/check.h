/* The C tests' one assertion: counts passed and failed checks, prints each failure. */
#ifndef PDEANIM_TESTS_CAPI_CHECK_H
#define PDEANIM_TESTS_CAPI_CHECK_H
#include <stdio.h>

static int passed = 0, failed = 0;
#define CHECK(cond)                                                            \
  do {                                                                         \
    if (cond) {                                                                \
      ++passed;                                                                \
    } else {                                                                   \
      ++failed;                                                                \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
    }                                                                          \
  } while (0)

#endif
