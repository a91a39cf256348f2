// Types of web/src/pdeanim.js: the pdeanim runtime (runtime/pdeanim.h) in WebAssembly.

/** The C API's result names (pdeanim_result_string), indexed by result code. */
export declare const RESULT_NAMES: readonly string[];

export type PdeanimResult =
  | 'Ok' | 'InvalidArgument' | 'Io' | 'Truncated' | 'BadMagic' | 'UnsupportedVersion' | 'ChecksumMismatch'
  | 'Corrupt' | 'LimitExceeded' | 'UnknownCriticalChunk' | 'ReservedBitSet' | 'NotAvailable' | 'BadInput'
  | 'Internal';

/** Thrown by every call that fails: `result` is the C API's result name, `code` its number. */
export declare class PdeanimError extends Error {
  readonly name: 'PdeanimError';
  readonly code: number;
  readonly result: PdeanimResult;
}

export interface LoadOptions {
  /** The bytes of pdeanim_wasm.wasm: no fetch (e.g. under node, or already downloaded). */
  wasmBinary?: ArrayBuffer | Uint8Array;
  /** Where to fetch pdeanim_wasm.wasm (default: beside dist/pdeanim_wasm.js). */
  wasmUrl?: string | URL;
  /** A separate module instance instead of the shared one. */
  fresh?: boolean;
}

export interface PdeanimRuntime {
  /** The runtime's version, "major.minor.patch" (the C API's pdeanim_version_string()). */
  readonly version: string;
  /**
   * Opens a complete .pdeanim file (the bytes are copied). Segments are decoded when an
   * evaluation needs them, one held; `decodeAll` decodes and holds all of them now (more
   * memory, faster playback, the same positions).
   */
  open(bytes: Uint8Array | ArrayBuffer | ArrayBufferView, options?: { decodeAll?: boolean }): PdeanimDecoder;
  /** A decoder fed with feed() as the file arrives. */
  createStream(): PdeanimDecoder;
}

export interface PdeanimDecoder {
  readonly streaming: boolean;
  /** Streams: true once the whole file arrived and checked out. */
  readonly done: boolean;
  readonly vertexCount: number;
  readonly triangleCount: number;
  readonly segmentCount: number;
  /** The time range, seconds. */
  readonly timeStart: number;
  readonly timeEnd: number;
  readonly sourceFps: number;
  readonly sourceFrames: number;
  /** Bytes the decoder holds in the module. */
  readonly memoryBytes: number;
  /** Streams: the next piece of the file, any size. The first error is sticky. */
  feed(bytes: Uint8Array | ArrayBuffer | ArrayBufferView): void;
  /** 3 vertex indices per triangle. */
  triangles(): Uint32Array;
  /** For t outside [timeStart, timeEnd]: 'clamp' (default) or 'loop'. */
  setTimePolicy(policy: 'clamp' | 'loop'): void;
  /** Source frames held around the loading time; 0 holds whole segments. */
  setWindowFrames(frames: number): void;
  /** Whether evaluate(t) can succeed now (a stream has t's segment). */
  available(t: number): boolean;
  /**
   * The pose at t seconds: 3 floats per vertex into `positions` and, if given,
   * area-weighted unit normals into `normals` (each at least 3 * vertexCount long).
   * Throws PdeanimError: NotAvailable, BadInput (t not finite), Corrupt, InvalidArgument.
   */
  evaluate(t: number, positions: Float32Array, normals?: Float32Array): void;
  /** Loads what evaluateRange(t, ...) needs (pdeanim_prepare; it may decode). */
  prepare(t: number): void;
  /**
   * After prepare(t): the positions of vertices [firstVertex, firstVertex + vertexCount)
   * at their places in `positions` (3 * this.vertexCount floats), nothing else written;
   * bit for bit those of evaluate(t). Throws NotAvailable when t is not prepared,
   * InvalidArgument for a range beyond the vertices.
   */
  evaluateRange(t: number, firstVertex: number, vertexCount: number, positions: Float32Array): void;
  /** Frees the decoder; later calls throw InvalidArgument. */
  close(): void;
}

/** Loads the WebAssembly module (once; later calls share it unless `fresh`). */
export declare function loadPdeanim(options?: LoadOptions): Promise<PdeanimRuntime>;
