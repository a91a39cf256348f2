// The in-page measurements of web/bench/run.mjs: pdeanim's WebAssembly evaluation against
// three's MeshoptDecoder decoding the same frames (a gltfpack'd morph-target .glb:
// 16-bit quantized targets through EXT_meshopt_compression), and the time to the first frame.
import { loadPdeanim } from '../src/pdeanim.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';

const now = () => performance.now();

async function bytesOf(url) {
  const r = await fetch(url, { cache: 'no-store' });
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return new Uint8Array(await r.arrayBuffer());
}

// Time to first frame from bytes in memory: compile + instantiate the module, open, evaluate
// the first pose. `wasmBinary` is fetched beforehand, so no network time is counted.
export async function firstFrame(url, wasmUrl) {
  const bytes = await bytesOf(url);
  const wasm = await bytesOf(wasmUrl);
  const t0 = now();
  const rt = await loadPdeanim({ fresh: true, wasmBinary: wasm });
  const t1 = now();
  const d = rt.open(bytes);
  const t2 = now();
  const p = new Float32Array(3 * d.vertexCount);
  d.evaluate(d.timeStart, p);
  const t3 = now();
  d.close();
  return { moduleMs: t1 - t0, openMs: t2 - t1, evaluateMs: t3 - t2, totalMs: t3 - t0 };
}

// pdeanim: every source frame in order (forward playback, positions only), best of `rounds`.
// mode 'open': a complete file's handle (segments decoded lazily, one held); 'stream': the
// file fed to a stream handle, which holds every segment decoded (more memory, no segment
// decodes during playback).
export async function pdeanimThroughput(url, rounds = 3, mode = 'open') {
  const rt = await loadPdeanim();
  const bytes = await bytesOf(url);
  let d;
  if (mode === 'stream') {
    d = rt.createStream();
    d.feed(bytes);
  } else {
    d = rt.open(bytes);
  }
  const p = new Float32Array(3 * d.vertexCount);
  const F = d.sourceFrames, fps = d.sourceFps, t0 = d.timeStart;
  let best = Infinity;
  for (let r = 0; r < rounds; ++r) {
    const a = now();
    for (let f = 0; f < F; ++f) d.evaluate(t0 + f / fps, p);
    best = Math.min(best, now() - a);
  }
  const out = { vertices: d.vertexCount, frames: F, bestMs: best, framesPerSecond: F / (best / 1000),
    vertexFramesPerSecond: (F * d.vertexCount) / (best / 1000) };
  d.close();
  return out;
}

// MeshoptDecoder: every morph target's POSITION view of a gltfpack'd .glb (one per frame
// after the first), decoded into one reused buffer, best of `rounds`.
export async function meshoptThroughput(url, rounds = 3) {
  await MeshoptDecoder.ready;
  const glb = await bytesOf(url);
  const dv = new DataView(glb.buffer, glb.byteOffset, glb.byteLength);
  const jsonLen = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLen)));
  const binStart = 20 + jsonLen + 8;
  // gltfpack packs the targets' accessors into a few shared views (one per stride): each
  // view is decoded once, and a frame is one target accessor of `count` vertices.
  const viewIds = new Set();
  let vertexFrames = 0, targets = 0, vertices = 0;
  const strides = {};
  for (const mesh of json.meshes)
    for (const prim of mesh.primitives)
      for (const target of prim.targets || []) {
        const acc = json.accessors[target.POSITION];
        viewIds.add(acc.bufferView);
        vertexFrames += acc.count;
        vertices = Math.max(vertices, acc.count);
        targets++;
      }
  const views = [...viewIds].map((i) => {
    const ext = json.bufferViews[i].extensions?.EXT_meshopt_compression;
    if (!ext || ext.buffer !== 0) throw new Error(`view ${i}: not EXT_meshopt_compression data in the BIN chunk`);
    strides[ext.byteStride] = (strides[ext.byteStride] || 0) + ext.count;
    const off = binStart + (ext.byteOffset || 0);
    return { ext, src: glb.subarray(off, off + ext.byteLength), out: new Uint8Array(ext.count * ext.byteStride) };
  });
  let best = Infinity;
  for (let r = 0; r < rounds; ++r) {
    const a = now();
    for (const v of views)
      MeshoptDecoder.decodeGltfBuffer(v.out, v.ext.count, v.ext.byteStride, v.src, v.ext.mode, v.ext.filter || 'NONE');
    best = Math.min(best, now() - a);
  }
  return { vertices, frames: targets, views: views.length, elementsByStride: strides,
    filter: views[0]?.ext.filter || 'NONE', supported: MeshoptDecoder.supported, bestMs: best,
    framesPerSecond: targets / (best / 1000), vertexFramesPerSecond: vertexFrames / (best / 1000) };
}

export async function hashes(urls) {
  const { wasmHashes } = await import('../test/tests.js');
  return wasmHashes(urls, 1 << 16);
}
