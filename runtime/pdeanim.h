/* pdeanim — the C API for runtimes (game engines, web players, bindings).
 *
 * Compiles as C99 and C++. Links against pdeanim_c = format/ + the runtime (the
 * Evaluator and pdeanim::Decoder, pdeanim_runtime) + zstd + xxhash: no encoder, no Eigen,
 * no Draco, no tinygltf (configure with -DPDEANIM_RUNTIME_ONLY=ON to build just these).
 *
 * Thread-safety: separate handles may be used from separate threads freely. On one
 * handle, pdeanim_evaluate, pdeanim_prepare, pdeanim_prefetch, pdeanim_evaluate_range and
 * the query functions may be called from several threads at once, as long as no
 * pdeanim_stream_feed or pdeanim_close runs at the same time on that handle. The library
 * never starts a thread (pdeanim_evaluate_range lets an engine spread a pose over its own
 * workers). All inputs are treated as untrusted: a corrupt or truncated file is an error
 * code, never a crash.
 */
#ifndef PDEANIM_H
#define PDEANIM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The library's version: PDEANIM_VERSION_MAJOR * 10000 + MINOR * 100 + PATCH (the
 * project's version; CMake checks these macros against it). pdeanim_version() is the
 * version of the library linked, PDEANIM_VERSION that of this header. */
#define PDEANIM_VERSION_MAJOR 0
#define PDEANIM_VERSION_MINOR 2
#define PDEANIM_VERSION_PATCH 0
#define PDEANIM_VERSION (PDEANIM_VERSION_MAJOR * 10000 + PDEANIM_VERSION_MINOR * 100 + PDEANIM_VERSION_PATCH)

/* Result codes: stable numbers, equal to pdeanim::ErrorCode. Functions that can fail
 * return one (an enum is int-sized in C, so the ABI is that of int). */
typedef enum pdeanim_result {
  PDEANIM_OK = 0,
  PDEANIM_INVALID_ARGUMENT = 1,
  PDEANIM_IO = 2,
  PDEANIM_TRUNCATED = 3,
  PDEANIM_BAD_MAGIC = 4,
  PDEANIM_UNSUPPORTED_VERSION = 5,
  PDEANIM_CHECKSUM_MISMATCH = 6,
  PDEANIM_CORRUPT = 7,
  PDEANIM_LIMIT_EXCEEDED = 8,
  PDEANIM_UNKNOWN_CRITICAL_CHUNK = 9,
  PDEANIM_RESERVED_BIT_SET = 10,
  PDEANIM_NOT_AVAILABLE = 11, /* e.g. the segment holding t has not been streamed in yet */
  PDEANIM_BAD_INPUT = 12,
  PDEANIM_INTERNAL = 13
} pdeanim_result;

typedef struct pdeanim_decoder pdeanim_decoder;

/* The linked library's version, as PDEANIM_VERSION ("0.2.0" as a static string). */
uint32_t pdeanim_version(void);
const char* pdeanim_version_string(void);

/* A static, human-readable name for a result code ("Truncated", ...). Never NULL. */
const char* pdeanim_result_string(int result);

/* Opens a complete file held in memory (copied; the caller may free data after). The
 * whole file is verified once; then only its static part stays decoded, and segments
 * are decoded when an evaluation needs them (one is cached), so the memory held is
 * about the file's size plus a few tens of bytes per vertex: the motion frames are held
 * only for the loaded segment's times, the triangles only once normals are asked for,
 * and a grid segment as the two frames around t plus its residuals (decoded forward as
 * t moves on; a jump back decodes from the segment's first frame, so random t in a long
 * grid segment is slower than playing it forward). */
pdeanim_result pdeanim_open_memory(const void* data, size_t size, pdeanim_decoder** out);
/* Opens a complete file from disk. */
pdeanim_result pdeanim_open_file(const char* path, pdeanim_decoder** out);
/* A streaming handle: feed bytes as they arrive with pdeanim_stream_feed. Counts and
 * evaluation become available once the static part (and then each segment) arrived. */
pdeanim_result pdeanim_stream_create(pdeanim_decoder** out);
/* Feeds the next `size` bytes of the file (any piece size). The first error is
 * sticky: later calls return it too. */
pdeanim_result pdeanim_stream_feed(pdeanim_decoder* decoder, const void* data, size_t size);
/* 1 once the whole file has arrived and checked out, else 0. */
int pdeanim_stream_done(const pdeanim_decoder* decoder);

/* Counts (0 before a stream's static part has arrived). */
uint32_t pdeanim_vertex_count(const pdeanim_decoder* decoder);
uint32_t pdeanim_triangle_count(const pdeanim_decoder* decoder);
uint32_t pdeanim_segment_count(const pdeanim_decoder* decoder);
/* Copies 3 * pdeanim_triangle_count() vertex indices into `indices` (a complete file
 * decodes them from its bytes unless normals were asked for, which keeps them). */
pdeanim_result pdeanim_triangles(const pdeanim_decoder* decoder, uint32_t* indices);
/* The animation's time range in seconds and the source frame rate and frame count. */
double pdeanim_time_start(const pdeanim_decoder* decoder);
double pdeanim_time_end(const pdeanim_decoder* decoder);
double pdeanim_source_fps(const pdeanim_decoder* decoder);
uint32_t pdeanim_source_frames(const pdeanim_decoder* decoder);

/* Time policy for t outside [start, end]: 0 = clamp (default), 1 = loop. Set before
 * evaluating (not concurrently with pdeanim_evaluate). */
pdeanim_result pdeanim_set_time_policy(pdeanim_decoder* decoder, int policy);

/* Complete files: a segment is held for a window of this many source frames around the
 * time that loaded it, and decoded again from the file bytes when an evaluation leaves
 * the window. A curve segment keeps its pieces from a quarter of the window before that
 * time to three quarters after; a grid segment keeps the residuals of the frames up to
 * three quarters ahead, and frees those of the frames it has decoded as playback moves
 * on. 0 holds whole segments: more memory, fewer decodes (a player that seeks at
 * random). The same positions either way. Default PDEANIM_DEFAULT_WINDOW_FRAMES. Not
 * concurrently with pdeanim_evaluate; streams ignore it (they hold every segment). */
#define PDEANIM_DEFAULT_WINDOW_FRAMES 0u
pdeanim_result pdeanim_set_window_frames(pdeanim_decoder* decoder, uint32_t frames);

/* 1 if pdeanim_evaluate(t) can succeed now (its segment, and between source frames of a
 * 2.3 file the segments of the frames around t, have arrived), else 0. */
int pdeanim_available(const pdeanim_decoder* decoder, double t);

/* Evaluates the pose at time t (seconds) into caller-owned buffers of
 * 3 * pdeanim_vertex_count() floats each, in the source vertex order. normals may be
 * NULL; if given, it receives area-weighted unit vertex normals. Thread-safe on one
 * handle (a complete file's segments are decoded on demand under a lock). At a source
 * frame time the pose is the file's closed form; between source frames of a 2.3 file
 * (spec §12.13) it is the blend of the poses at the (up to four) frames around t, which
 * the handle evaluates once and holds (up to 4 poses, in pdeanim_memory_bytes); such
 * evaluations on one handle run one at a time.
 * Results: PDEANIM_OK; PDEANIM_NOT_AVAILABLE if t's segment has not been streamed in
 * yet (retry once more bytes arrived); PDEANIM_BAD_INPUT if t is NaN or +-Inf (never
 * NOT_AVAILABLE: waiting would not help); PDEANIM_INVALID_ARGUMENT for a NULL decoder
 * or positions; PDEANIM_CORRUPT if the file's values would give a non-finite position
 * (no position is ever NaN or Inf on PDEANIM_OK). On failure the message is
 * pdeanim_evaluate_error(). */
pdeanim_result pdeanim_evaluate(const pdeanim_decoder* decoder, double t, float* positions, float* normals);

/* Evaluation on the engine's own workers (the library never starts a thread): one
 * pdeanim_prepare(t) loads what t needs (its segment, window, motion knots, grid frames;
 * like pdeanim_evaluate, it may decode), then any number of pdeanim_evaluate_range calls at
 * that t, on any threads at once, each writing the positions of vertices [first_vertex,
 * first_vertex + vertex_count) at their places in a buffer of 3 * pdeanim_vertex_count()
 * floats (in the source vertex order; nothing outside the range is written), bit for bit
 * those of pdeanim_evaluate(t). pdeanim_evaluate_range only reads: it never loads, and
 * returns PDEANIM_NOT_AVAILABLE when t needs what is not loaded (no pdeanim_prepare(t), or
 * a later prepare or evaluation at another t replaced it): prepare again. Its cost is the
 * curves with a vertex in the range (the first pdeanim_prepare builds the table that finds
 * them: 8 bytes per curve, counted by pdeanim_memory_bytes). Normals need the triangles around each vertex and
 * are not offered over a range: normals must be NULL (PDEANIM_INVALID_ARGUMENT otherwise;
 * use pdeanim_evaluate). Other results as pdeanim_evaluate, plus PDEANIM_INVALID_ARGUMENT
 * for a range beyond the vertices; the message of a failure of either call is
 * pdeanim_evaluate_error(). A stream's pdeanim_prepare loads nothing: PDEANIM_OK once t's
 * segment has arrived. */
pdeanim_result pdeanim_prepare(pdeanim_decoder* decoder, double t);
pdeanim_result pdeanim_evaluate_range(const pdeanim_decoder* decoder, double t, uint32_t first_vertex,
                                      uint32_t vertex_count, float* positions, float* normals);

/* Decoding ahead on the engine's own worker (the library never starts a thread):
 * pdeanim_prefetch(t) decodes what an evaluation at t will need (the segment holding t's
 * last source frame, its motion knots) into a spare slot of the handle while other
 * threads go on evaluating what is loaded; the first pdeanim_evaluate or pdeanim_prepare
 * that needs it takes it over without decoding. Call it with a t ahead of playback (one
 * segment ahead, (end - start) / pdeanim_segment_count, is far enough) so that playback
 * never waits for a decode. One prefetched segment is held (counted by pdeanim_memory_bytes); a
 * later prefetch at another segment replaces it. PDEANIM_OK also when t's segment is
 * already loaded or prefetched, and for a stream (it holds every segment as it arrives).
 * May run concurrently with pdeanim_evaluate, pdeanim_prepare, pdeanim_evaluate_range and
 * the queries; not with pdeanim_stream_feed or pdeanim_close. Results as pdeanim_prepare;
 * the message of a failure is pdeanim_evaluate_error(). */
pdeanim_result pdeanim_prefetch(pdeanim_decoder* decoder, double t);

/* The message of the calling thread's last failed pdeanim_evaluate, pdeanim_prepare,
 * pdeanim_prefetch or pdeanim_evaluate_range ("" if none). Per thread (they may run on several threads at
 * once): valid until that thread's next such call. */
const char* pdeanim_evaluate_error(void);

/* Bytes this handle holds (file bytes, decoded static part, cached segments). */
size_t pdeanim_memory_bytes(const pdeanim_decoder* decoder);
/* The most bytes held at once by a complete file's handle since open, counting the
 * buffers of each lazy decode while it runs (a segment, the motion knots, the
 * triangles); open's one check of the whole file is not counted. For streams, as
 * pdeanim_memory_bytes. */
size_t pdeanim_memory_peak_bytes(const pdeanim_decoder* decoder);

/* The message of the last failure on this handle ("" if none). Not synchronized: read
 * it from the thread that got the error, before calling into the handle again. */
const char* pdeanim_last_error(const pdeanim_decoder* decoder);

/* Frees the handle (NULL is fine). */
void pdeanim_close(pdeanim_decoder* decoder);

#ifdef __cplusplus
}
#endif

#endif /* PDEANIM_H */
