/* The C API, compiled as C99: open, query, evaluate, stream, bad files, threads, close.
 * usage: pdeanim_capi_test FILE.pdeanim DECODED.pc2
 * DECODED.pc2 is `pdeanim decode FILE` (the source frame times): every evaluation here
 * must equal it bit for bit (same library, same evaluation path). Prints
 * "N passed, M failed". */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/runtime/capi/check.h"
#include "runtime/pdeanim.h"


static unsigned char* readAll(const char* path, size_t* size) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char* data = (unsigned char*)malloc(n > 0 ? (size_t)n : 1);
  if (data && fread(data, 1, (size_t)n, f) != (size_t)n) {
    free(data);
    data = NULL;
  }
  fclose(f);
  *size = (size_t)n;
  return data;
}

static uint32_t le32(const unsigned char* p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

struct ThreadArgs {
  const pdeanim_decoder* d;
  double t;
  float* out;
  int rc;
};

static void* evalThread(void* p) {
  struct ThreadArgs* a = (struct ThreadArgs*)p;
  int i;
  for (i = 0; i < 50; ++i) a->rc |= pdeanim_evaluate(a->d, a->t, a->out, NULL);
  return NULL;
}

int main(int argc, char** argv) {
  size_t size = 0, pc2_size = 0;
  unsigned char *file, *pc2;
  pdeanim_decoder* d = NULL;
  uint32_t v, frames, f, i;
  float *pos, *normals, *other;
  double fps;
  if (argc != 3) {
    fprintf(stderr, "usage: %s FILE.pdeanim DECODED.pc2\n", argv[0]);
    return 2;
  }
  file = readAll(argv[1], &size);
  pc2 = readAll(argv[2], &pc2_size);
  if (!file || !pc2 || pc2_size < 32) {
    fprintf(stderr, "cannot read inputs\n");
    return 2;
  }

  /* Open from file, counts. */
  CHECK(pdeanim_open_file(argv[1], &d) == PDEANIM_OK);
  CHECK(d != NULL);
  if (!d) return 1;
  v = pdeanim_vertex_count(d);
  frames = pdeanim_source_frames(d);
  fps = pdeanim_source_fps(d);
  CHECK(v == le32(pc2 + 16));
  CHECK(frames == le32(pc2 + 28));
  CHECK(pc2_size == 32 + (size_t)v * frames * 12);
  CHECK(pdeanim_triangle_count(d) > 0);
  CHECK(pdeanim_segment_count(d) >= 1);
  CHECK(pdeanim_time_end(d) >= pdeanim_time_start(d));
  pos = (float*)malloc(sizeof(float) * 3 * v);
  normals = (float*)malloc(sizeof(float) * 3 * v);
  other = (float*)malloc(sizeof(float) * 3 * v);
  {
    uint32_t* tri = (uint32_t*)malloc(sizeof(uint32_t) * 3 * pdeanim_triangle_count(d));
    int ok = pdeanim_triangles(d, tri) == PDEANIM_OK;
    for (i = 0; ok && i < 3 * pdeanim_triangle_count(d); ++i) ok = tri[i] < v;
    CHECK(ok);
    free(tri);
  }

  /* Every source frame equals the decoded PC2, bit for bit. */
  {
    int same = 1;
    for (f = 0; f < frames; ++f) {
      float expect;
      if (pdeanim_evaluate(d, f / fps, pos, NULL) != PDEANIM_OK) same = 0;
      for (i = 0; same && i < 3 * v; ++i) {
        memcpy(&expect, pc2 + 32 + ((size_t)f * v * 3 + i) * 4, 4); /* little-endian host */
        if (pos[i] != expect) same = 0;
      }
    }
    CHECK(same);
  }
  /* With a 2-frame window (segments held for a short time only), backward over every
   * source frame: the same bits; then whole segments again. */
  {
    int same = 1;
    CHECK(pdeanim_set_window_frames(d, 2) == PDEANIM_OK);
    for (f = frames; f-- > 0;) {
      float expect;
      if (pdeanim_evaluate(d, f / fps, pos, NULL) != PDEANIM_OK) same = 0;
      for (i = 0; same && i < 3 * v; ++i) {
        memcpy(&expect, pc2 + 32 + ((size_t)f * v * 3 + i) * 4, 4);
        if (pos[i] != expect) same = 0;
      }
    }
    CHECK(same);
    CHECK(pdeanim_set_window_frames(d, 0) == PDEANIM_OK);
    CHECK(pdeanim_set_window_frames(NULL, 0) == PDEANIM_INVALID_ARGUMENT);
  }
  /* The engine-scheduled path: pdeanim_prepare, then three vertex ranges give every third
   * source frame of the decoded PC2, bit for bit; and the library's version. */
  CHECK(pdeanim_version() == PDEANIM_VERSION);
  CHECK(pdeanim_version_string()[0] != 0);
  {
    float* r = (float*)malloc(sizeof(float) * 3 * v);
    int same = r != NULL;
    uint32_t k;
    for (f = 0; same && f < frames; f += 3) {
      if (pdeanim_prepare(d, f / fps) != PDEANIM_OK) same = 0;
      for (k = 0; k < 3; ++k) {
        const uint32_t b = (uint32_t)((uint64_t)v * k / 3), e = (uint32_t)((uint64_t)v * (k + 1) / 3);
        if (pdeanim_evaluate_range(d, f / fps, b, e - b, r, NULL) != PDEANIM_OK) same = 0;
      }
      if (same && memcmp(r, pc2 + 32 + (size_t)f * v * 12, (size_t)v * 12) != 0) same = 0; /* little-endian host */
    }
    CHECK(same);
    if (r) CHECK(pdeanim_evaluate_range(d, 0.0, 0, v, r, r) == PDEANIM_INVALID_ARGUMENT);
    free(r);
  }
  /* Normals: unit length where defined; between frames works too. */
  CHECK(pdeanim_evaluate(d, 0.5 * (pdeanim_time_start(d) + pdeanim_time_end(d)) + 0.001, pos, normals) == PDEANIM_OK);
  {
    int unit = 1;
    for (i = 0; i < v; ++i) {
      const float l = sqrtf(normals[3 * i] * normals[3 * i] + normals[3 * i + 1] * normals[3 * i + 1] +
                            normals[3 * i + 2] * normals[3 * i + 2]);
      if (l != 0.0f && fabsf(l - 1.0f) > 1e-4f) unit = 0;
    }
    CHECK(unit);
  }
  CHECK(pdeanim_evaluate(d, 0.0, NULL, NULL) == PDEANIM_INVALID_ARGUMENT);

  /* Two threads on one handle: identical results. */
  {
    pthread_t a, b;
    struct ThreadArgs ta, tb;
    float* pa = (float*)malloc(sizeof(float) * 3 * v);
    float* pb = (float*)malloc(sizeof(float) * 3 * v);
    ta.d = tb.d = d;
    ta.t = tb.t = 0.37 * pdeanim_time_end(d);
    ta.out = pa;
    tb.out = pb;
    ta.rc = tb.rc = 0;
    pthread_create(&a, NULL, evalThread, &ta);
    pthread_create(&b, NULL, evalThread, &tb);
    pthread_join(a, NULL);
    pthread_join(b, NULL);
    CHECK(ta.rc == 0 && tb.rc == 0);
    CHECK(memcmp(pa, pb, sizeof(float) * 3 * v) == 0);
    free(pa);
    free(pb);
  }

  /* t = NaN or +-Inf is bad input with a message, never NOT_AVAILABLE (an
   * engine waiting for data would wait forever), on complete files and streams alike. */
  {
    const double bad_t[3] = {NAN, INFINITY, -INFINITY};
    int k;
    for (k = 0; k < 3; ++k) {
      CHECK(pdeanim_evaluate(d, bad_t[k], pos, NULL) == PDEANIM_BAD_INPUT);
      CHECK(strstr(pdeanim_evaluate_error(), "finite") != NULL);
    }
    CHECK(pdeanim_evaluate(d, 0.0, pos, NULL) == PDEANIM_OK);
    {
      pdeanim_decoder* s = NULL;
      CHECK(pdeanim_stream_create(&s) == PDEANIM_OK);
      CHECK(pdeanim_evaluate(s, NAN, pos, NULL) == PDEANIM_BAD_INPUT);
      pdeanim_close(s);
    }
  }

  /* Streaming in 7-byte pieces: not available before its segment arrives, then equal. */
  {
    pdeanim_decoder* s = NULL;
    size_t off = 0;
    int seen_unavailable = 0, rc = PDEANIM_OK;
    const double t_last = pdeanim_time_end(d);
    CHECK(pdeanim_stream_create(&s) == PDEANIM_OK);
    CHECK(pdeanim_evaluate(s, 0.0, pos, NULL) == PDEANIM_NOT_AVAILABLE);
    while (off < size && rc == PDEANIM_OK) {
      const size_t n = size - off < 7 ? size - off : 7;
      rc = pdeanim_stream_feed(s, file + off, n);
      off += n;
      if (pdeanim_vertex_count(s) > 0 && !pdeanim_available(s, t_last)) {
        seen_unavailable = 1;
        if (pdeanim_evaluate(s, t_last, pos, NULL) != PDEANIM_NOT_AVAILABLE) seen_unavailable = -1000;
      }
    }
    CHECK(rc == PDEANIM_OK);
    CHECK(seen_unavailable == 1);
    CHECK(pdeanim_stream_done(s) == 1);
    CHECK(pdeanim_evaluate(s, t_last, pos, NULL) == PDEANIM_OK);
    CHECK(pdeanim_evaluate(d, t_last, other, NULL) == PDEANIM_OK);
    CHECK(memcmp(pos, other, sizeof(float) * 3 * v) == 0);
    pdeanim_close(s);
  }

  /* Bad files: truncated, one flipped byte, garbage; clean error codes. */
  {
    pdeanim_decoder* bad = NULL;
    int rc = pdeanim_open_memory(file, size / 2, &bad);
    CHECK(rc != PDEANIM_OK && bad == NULL);
    file[size / 3] ^= 0x40;
    rc = pdeanim_open_memory(file, size, &bad);
    CHECK(rc != PDEANIM_OK && bad == NULL);
    file[size / 3] ^= 0x40;
    rc = pdeanim_open_memory("not a pdeanim file", 18, &bad);
    CHECK(rc == PDEANIM_BAD_MAGIC || rc == PDEANIM_TRUNCATED);
    CHECK(strlen(pdeanim_result_string(rc)) > 0);
    CHECK(pdeanim_open_file("/nonexistent/x.pdeanim", &bad) == PDEANIM_IO);
    CHECK(pdeanim_open_memory(file, size, &bad) == PDEANIM_OK);
    pdeanim_close(bad);
  }
  /* Loop policy wraps around. */
  CHECK(pdeanim_set_time_policy(d, 1) == PDEANIM_OK);
  {
    const double dur = pdeanim_time_end(d) - pdeanim_time_start(d);
    CHECK(pdeanim_evaluate(d, pdeanim_time_start(d) + 0.25 * dur, pos, NULL) == PDEANIM_OK);
    CHECK(pdeanim_evaluate(d, pdeanim_time_start(d) + 2.25 * dur, other, NULL) == PDEANIM_OK);
    {
      float worst = 0.0f;
      for (i = 0; i < 3 * v; ++i) worst = fmaxf(worst, fabsf(pos[i] - other[i]));
      CHECK(worst < 1e-3f);
    }
  }
  pdeanim_close(d);
  pdeanim_close(NULL);
  free(pos);
  free(normals);
  free(other);
  free(file);
  free(pc2);
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
