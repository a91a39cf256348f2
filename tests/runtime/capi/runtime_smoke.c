/* The runtime alone: built by the PDEANIM_RUNTIME_ONLY configuration, which links
 * format/ + codec's runtime (the Evaluator) + the C API and finds neither Eigen nor
 * any encoder library (scripts/test.sh). Opens each file given, checks its counts,
 * evaluates it at every source frame time and between them, and requires finite
 * positions; the zstd and raw copies of one golden file must evaluate identically.
 * usage: pdeanim_runtime_smoke A.pdeanim [B.pdeanim ...]   prints "N passed, M failed" */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/runtime/capi/check.h"
#include "runtime/pdeanim.h"


/* Evaluates `path` at frame times and midpoints; returns a checksum of all positions. */
static double evaluateAll(const char* path) {
  pdeanim_decoder* d = NULL;
  const int r = pdeanim_open_file(path, &d);
  CHECK(r == PDEANIM_OK);
  if (r != PDEANIM_OK) {
    fprintf(stderr, "%s: %s\n", path, pdeanim_result_string(r));
    return 0.0;
  }
  const uint32_t v = pdeanim_vertex_count(d), frames = pdeanim_source_frames(d);
  const double fps = pdeanim_source_fps(d), t0 = pdeanim_time_start(d);
  CHECK(v > 0);
  CHECK(frames > 0);
  CHECK(fps > 0);
  float* p = (float*)malloc(3 * (size_t)v * sizeof(float));
  double sum = 0.0;
  int finite = 1;
  for (uint32_t f = 0; f < 2 * frames; ++f) {
    const double t = t0 + 0.5 * f / fps;
    if (pdeanim_evaluate(d, t, p, NULL) != PDEANIM_OK) {
      finite = 0;
      break;
    }
    for (size_t i = 0; i < 3 * (size_t)v; ++i) {
      if (!isfinite(p[i])) finite = 0;
      sum += p[i] * (double)(i % 7 + 1);
    }
  }
  CHECK(finite);
  CHECK(pdeanim_memory_bytes(d) > 0);
  free(p);
  pdeanim_close(d);
  printf("%s: %u vertices, %u frames, checksum %.9g\n", path, v, frames, sum);
  return sum;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s A.pdeanim [B.pdeanim ...]\n", argv[0]);
    return 2;
  }
  double first_pair[2] = {0, 0};
  for (int i = 1; i < argc; ++i) {
    const double s = evaluateAll(argv[i]);
    if (i <= 2) first_pair[i - 1] = s;
  }
  /* The first two files hold one animation, coded differently. */
  if (argc >= 3) CHECK(first_pair[0] == first_pair[1]);
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
