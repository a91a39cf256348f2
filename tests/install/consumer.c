/* A program outside the project that uses only the installed pdeanim: opens a file, evaluates
   it at three times and prints the vertex count and a hash of the positions (FNV-1a over
   their bytes), so that the shared and the static build can be compared. */
#include <pdeanim.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: consumer FILE.pdeanim\n");
    return 2;
  }
  pdeanim_decoder* d = NULL;
  int rc = pdeanim_open_file(argv[1], &d);
  if (rc != PDEANIM_OK) {
    fprintf(stderr, "open: %s\n", pdeanim_result_string(rc));
    return 1;
  }
  const uint32_t n = pdeanim_vertex_count(d);
  float* p = (float*)malloc((size_t)n * 3 * sizeof(float) + 1);
  uint64_t h = 1469598103934665603ull;
  const double t0 = pdeanim_time_start(d), t1 = pdeanim_time_end(d);
  for (int i = 0; i < 3 && p; ++i) {
    rc = pdeanim_evaluate(d, t0 + (t1 - t0) * i / 2.0, p, NULL);
    if (rc != PDEANIM_OK) {
      fprintf(stderr, "evaluate: %s\n", pdeanim_result_string(rc));
      return 1;
    }
    const unsigned char* b = (const unsigned char*)p;
    for (size_t k = 0; k < (size_t)n * 3 * sizeof(float); ++k) h = (h ^ b[k]) * 1099511628211ull;
  }
  printf("%u %016llx\n", n, (unsigned long long)h);
  free(p);
  pdeanim_close(d);
  return 0;
}
