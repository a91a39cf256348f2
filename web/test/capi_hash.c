/* The C API's reference for the browser tests (web/test/run.mjs): for each file, one JSON
 * line with its counts and a hash of the positions (and, at source frames, the normals)
 * at the sample times of web/test/samples.js: t0 + k / (4 fps) for k = -1 .. 4 frames + 1,
 * i.e. every source frame, three times between each two, and one each side of the range.
 * The hash is FNV-1a over the 32-bit words of the floats, so equal hashes mean equal bits.
 * usage: pdeanim_capi_hash A.pdeanim [B.pdeanim ...] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "runtime/pdeanim.h"

static unsigned fnv(const float* v, size_t n) {
  unsigned h = 2166136261u;
  for (size_t i = 0; i < n; ++i) {
    unsigned w;
    memcpy(&w, v + i, 4);
    h = (h ^ w) * 16777619u;
  }
  return h;
}

int main(int argc, char** argv) {
  for (int a = 1; a < argc; ++a) {
    pdeanim_decoder* d = NULL;
    const int r = pdeanim_open_file(argv[a], &d);
    if (r != PDEANIM_OK) {
      printf("{\"file\":\"%s\",\"error\":\"%s\"}\n", argv[a], pdeanim_result_string(r));
      pdeanim_close(d);
      continue;
    }
    const uint32_t v = pdeanim_vertex_count(d), frames = pdeanim_source_frames(d);
    const double fps = pdeanim_source_fps(d), t0 = pdeanim_time_start(d);
    float* p = (float*)malloc(3 * (size_t)v * sizeof(float) + 4);
    float* q = (float*)malloc(3 * (size_t)v * sizeof(float) + 4);
    printf("{\"file\":\"%s\",\"vertices\":%u,\"triangles\":%u,\"segments\":%u,\"frames\":%u,\"fps\":%.17g,"
           "\"t0\":%.17g,\"t1\":%.17g,\"samples\":[", argv[a], v, pdeanim_triangle_count(d),
           pdeanim_segment_count(d), frames, fps, t0, pdeanim_time_end(d));
    for (long k = -1; k <= 4 * (long)frames + 1; ++k) {
      const double t = t0 + (double)k / (4.0 * fps);
      const int with_normals = k % 4 == 0;
      const int e = pdeanim_evaluate(d, t, p, with_normals ? q : NULL);
      if (k > -1) printf(",");
      if (e != PDEANIM_OK)
        printf("\"%s\"", pdeanim_result_string(e));
      else if (with_normals)
        printf("\"%08x/%08x\"", fnv(p, 3 * (size_t)v), fnv(q, 3 * (size_t)v));
      else
        printf("\"%08x\"", fnv(p, 3 * (size_t)v));
    }
    printf("]}\n");
    free(p);
    free(q);
    pdeanim_close(d);
  }
  return 0;
}
