// pdeanim in the browser: a small typed API over the runtime's C API (runtime/pdeanim.h)
// compiled to WebAssembly (web/build.sh). Types: pdeanim.d.ts.
import createPdeanimModule from '../dist/pdeanim_wasm.js';

// The C API's result names (pdeanim_result_string), by code: also available before the
// module is loaded, and for the codes the JS side raises itself.
const RESULT_NAMES = ['Ok', 'InvalidArgument', 'Io', 'Truncated', 'BadMagic', 'UnsupportedVersion',
  'ChecksumMismatch', 'Corrupt', 'LimitExceeded', 'UnknownCriticalChunk', 'ReservedBitSet', 'NotAvailable',
  'BadInput', 'Internal'];

/** An error of the runtime: `result` is the C API's result name ("Truncated", "Corrupt", ...). */
export class PdeanimError extends Error {
  constructor(code, result, detail) {
    super(detail ? `${result}: ${detail}` : result);
    this.name = 'PdeanimError';
    this.code = code;
    this.result = result;
  }
}

let modulePromise = null;

/**
 * Loads the WebAssembly runtime once (later calls share it). `options.wasmBinary` (the
 * bytes of pdeanim_wasm.wasm) skips the fetch; `options.wasmUrl` says where to fetch it
 * from (default: beside pdeanim_wasm.js).
 */
export function loadPdeanim(options = {}) {
  if (modulePromise && !options.fresh) return modulePromise;
  const init = {};
  if (options.wasmBinary) init.wasmBinary = options.wasmBinary;
  if (options.wasmUrl) init.locateFile = () => String(options.wasmUrl);
  const p = createPdeanimModule(init).then((m) => new PdeanimRuntime(m));
  if (!options.fresh) modulePromise = p;
  return p;
}

class PdeanimRuntime {
  constructor(m) {
    this._m = m;
    this._handleSlot = m._malloc(4);
  }

  /** The runtime's version, "major.minor.patch" (pdeanim_version_string). */
  get version() { return this._m.UTF8ToString(this._m._pdeanim_version_string()); }

  _error(code, handle) {
    const m = this._m;
    const name = m.UTF8ToString(m._pdeanim_result_string(code));
    const detail = handle ? m.UTF8ToString(m._pdeanim_last_error(handle)) : '';
    return new PdeanimError(code, name, detail);
  }

  // Runs a call into the module; an abort of the module (e.g. out of memory) becomes an
  // "Internal" PdeanimError instead of an exception of another kind.
  _call(fn) {
    try {
      return fn();
    } catch (e) {
      if (e instanceof PdeanimError) throw e;
      throw new PdeanimError(13, RESULT_NAMES[13], String(e && e.message ? e.message : e));
    }
  }

  /**
   * Opens a complete file held in `bytes` (copied into the module). The handle decodes a
   * segment when an evaluation needs it and holds one (pdeanim_open_memory);
   * `{ decodeAll: true }` instead decodes every segment now and holds them (a stream
   * handle fed the whole file): more memory, no segment decode during playback, the same
   * positions.
   */
  open(bytes, options = {}) {
    const data = toBytes(bytes);
    if (options.decodeAll) {
      const d = this.createStream();
      try {
        d.feed(data);
        if (!d.done) throw new PdeanimError(3, RESULT_NAMES[3], 'the file ends before its footer');
      } catch (e) {
        d.close();
        throw e;
      }
      return d;
    }
    return this._call(() => {
      const m = this._m;
      const ptr = m._malloc(Math.max(1, data.length));
      if (!ptr) throw new PdeanimError(8, RESULT_NAMES[8], 'out of memory for the file bytes');
      m.HEAPU8.set(data, ptr);
      const r = m._pdeanim_open_memory(ptr, data.length, this._handleSlot);
      m._free(ptr);
      const h = m.HEAPU32[this._handleSlot >> 2];
      if (r !== 0) {
        const err = this._error(r, h);
        if (h) m._pdeanim_close(h);
        throw err;
      }
      return new PdeanimDecoder(this, h, false);
    });
  }

  /** A streaming decoder: feed(bytes) the file in pieces of any size as they arrive. */
  createStream() {
    return this._call(() => {
      const m = this._m;
      const r = m._pdeanim_stream_create(this._handleSlot);
      const h = m.HEAPU32[this._handleSlot >> 2];
      if (r !== 0) throw this._error(r, h);
      return new PdeanimDecoder(this, h, true);
    });
  }
}

class PdeanimDecoder {
  constructor(runtime, handle, streaming) {
    this._rt = runtime;
    this._m = runtime._m;
    this._h = handle;
    this.streaming = streaming;
    this._scratch = 0;      // wasm buffer for positions then normals
    this._scratchFloats = 0;
  }

  _live() {
    if (!this._h) throw new PdeanimError(1, RESULT_NAMES[1], 'decoder is closed');
    return this._h;
  }

  /** Streams: feeds the next piece of the file. The first error is sticky. */
  feed(bytes) {
    const h = this._live();
    const data = toBytes(bytes);
    this._rt._call(() => {
      const m = this._m;
      const ptr = m._malloc(Math.max(1, data.length));
      if (!ptr) throw new PdeanimError(8, RESULT_NAMES[8], 'out of memory for the piece');
      m.HEAPU8.set(data, ptr);
      const r = m._pdeanim_stream_feed(h, ptr, data.length);
      m._free(ptr);
      if (r !== 0) throw this._rt._error(r, h);
    });
  }

  /** Streams: true once the whole file arrived and checked out (complete files: true). */
  get done() { return this._m._pdeanim_stream_done(this._live()) !== 0; }
  get vertexCount() { return this._m._pdeanim_vertex_count(this._live()) >>> 0; }
  get triangleCount() { return this._m._pdeanim_triangle_count(this._live()) >>> 0; }
  get segmentCount() { return this._m._pdeanim_segment_count(this._live()) >>> 0; }
  get timeStart() { return this._m._pdeanim_time_start(this._live()); }
  get timeEnd() { return this._m._pdeanim_time_end(this._live()); }
  get sourceFps() { return this._m._pdeanim_source_fps(this._live()); }
  get sourceFrames() { return this._m._pdeanim_source_frames(this._live()) >>> 0; }
  get memoryBytes() { return this._m._pdeanim_memory_bytes(this._live()) >>> 0; }

  /** The triangles' vertex indices, 3 per triangle. */
  triangles() {
    const h = this._live();
    return this._rt._call(() => {
      const m = this._m;
      const n = 3 * this.triangleCount;
      const ptr = m._malloc(Math.max(4, 4 * n));
      const r = m._pdeanim_triangles(h, ptr);
      const out = new Uint32Array(m.HEAPU8.buffer, ptr, n).slice();
      m._free(ptr);
      if (r !== 0) throw this._rt._error(r, h);
      return out;
    });
  }

  /** 'clamp' (default) or 'loop' for t outside [timeStart, timeEnd]. */
  setTimePolicy(policy) {
    const code = policy === 'loop' ? 1 : policy === 'clamp' ? 0 : -1;
    if (code < 0) throw new PdeanimError(1, RESULT_NAMES[1], `time policy ${policy}`);
    const r = this._m._pdeanim_set_time_policy(this._live(), code);
    if (r !== 0) throw this._rt._error(r, this._h);
  }

  /** Source frames held around the loading time (0: whole segments; see pdeanim.h). */
  setWindowFrames(frames) {
    const r = this._m._pdeanim_set_window_frames(this._live(), frames >>> 0);
    if (r !== 0) throw this._rt._error(r, this._h);
  }

  /** Whether evaluate(t) can succeed now (a stream has t's segment). */
  available(t) { return this._m._pdeanim_available(this._live(), t) !== 0; }

  /**
   * The pose at time t (seconds) into `positions` (3 floats per vertex, source order) and,
   * if given, area-weighted unit normals into `normals`. Throws a PdeanimError
   * ("NotAvailable", "BadInput", "Corrupt", ...) on failure.
   */
  evaluate(t, positions, normals) {
    const h = this._live();
    const n = 3 * this.vertexCount;
    if (!(positions instanceof Float32Array) || positions.length < n)
      throw new PdeanimError(1, RESULT_NAMES[1], `positions must be a Float32Array of ${n} floats`);
    if (normals && (!(normals instanceof Float32Array) || normals.length < n))
      throw new PdeanimError(1, RESULT_NAMES[1], `normals must be a Float32Array of ${n} floats`);
    this._rt._call(() => {
      const m = this._m;
      const p = this._pose(n, normals ? n : 0), q = normals ? p + 4 * n : 0;
      const r = m._pdeanim_evaluate(h, t, p, q);
      if (r !== 0) throw this._evalError(r);
      const heap = m.HEAPF32;
      positions.set(heap.subarray(p >> 2, (p >> 2) + n));
      if (normals) normals.set(heap.subarray(q >> 2, (q >> 2) + n));
    });
  }

  // The wasm heap buffer of the pose (n floats, then `extra` for normals), kept between calls.
  _pose(n, extra) {
    const m = this._m;
    const need = n + extra;
    if (this._scratchFloats < need) {
      if (this._scratch) m._free(this._scratch);
      this._scratch = m._malloc(4 * need);
      this._scratchFloats = this._scratch ? need : 0;
      if (!this._scratch) throw new PdeanimError(8, RESULT_NAMES[8], 'out of memory for the pose');
    }
    return this._scratch;
  }

  // The PdeanimError of a failed evaluate, prepare or evaluateRange (its message is
  // pdeanim_evaluate_error's).
  _evalError(r) {
    const m = this._m;
    return new PdeanimError(r, m.UTF8ToString(m._pdeanim_result_string(r)), m.UTF8ToString(m._pdeanim_evaluate_error()));
  }

  /**
   * Loads what evaluateRange(t, ...) needs (pdeanim_prepare: t's segment, window, motion
   * knots; it may decode). Throws a PdeanimError on failure.
   */
  prepare(t) {
    const h = this._live();
    this._rt._call(() => {
      const r = this._m._pdeanim_prepare(h, t);
      if (r !== 0) throw this._evalError(r);
    });
  }

  /**
   * The positions of vertices [firstVertex, firstVertex + vertexCount) at t, after
   * prepare(t), written at their places in `positions` (3 floats per vertex of the whole
   * pose, source order) and nothing else (pdeanim_evaluate_range): bit for bit those of
   * evaluate(t). Throws "NotAvailable" when t is not prepared, "InvalidArgument" for a
   * range beyond the vertices.
   */
  evaluateRange(t, firstVertex, vertexCount, positions) {
    const h = this._live();
    const n = 3 * this.vertexCount;
    if (!(positions instanceof Float32Array) || positions.length < n)
      throw new PdeanimError(1, RESULT_NAMES[1], `positions must be a Float32Array of ${n} floats`);
    const first = firstVertex >>> 0, count = vertexCount >>> 0;
    if (first !== firstVertex || count !== vertexCount)
      throw new PdeanimError(1, RESULT_NAMES[1], `vertex range ${firstVertex}, ${vertexCount} is not two counts`);
    this._rt._call(() => {
      const m = this._m;
      const p = this._pose(n, 0);
      const r = m._pdeanim_evaluate_range(h, t, first, count, p, 0);
      if (r !== 0) throw this._evalError(r);
      const at = (p >> 2) + 3 * first;
      positions.set(m.HEAPF32.subarray(at, at + 3 * count), 3 * first);
    });
  }

  /** Frees the decoder (later calls throw "InvalidArgument"). */
  close() {
    if (!this._h) return;
    const m = this._m;
    if (this._scratch) m._free(this._scratch);
    this._scratch = 0;
    this._scratchFloats = 0;
    m._pdeanim_close(this._h);
    this._h = 0;
  }
}

function toBytes(b) {
  if (b instanceof Uint8Array) return b;
  if (b instanceof ArrayBuffer) return new Uint8Array(b);
  if (ArrayBuffer.isView(b)) return new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
  throw new PdeanimError(1, RESULT_NAMES[1], 'bytes must be a Uint8Array, an ArrayBuffer or a view');
}

export { RESULT_NAMES };
