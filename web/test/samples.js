// The sample times and the hash of capi_hash.c, for the browser side: t0 + k / (4 fps) for
// k = -1 .. 4 frames + 1 (normals at every source frame), FNV-1a over the floats' words.
export function fnv(floats) {
  const w = new Uint32Array(floats.buffer, floats.byteOffset, floats.length);
  let h = 2166136261;
  for (let i = 0; i < w.length; ++i) h = Math.imul(h ^ w[i], 16777619) >>> 0;
  return h.toString(16).padStart(8, '0');
}

// The hashes of decoder `d` at every sample time, in capi_hash.c's form.
export function sampleHashes(d) {
  const n = 3 * d.vertexCount, frames = d.sourceFrames, fps = d.sourceFps, t0 = d.timeStart;
  const p = new Float32Array(n), q = new Float32Array(n);
  const out = [];
  for (let k = -1; k <= 4 * frames + 1; ++k) {
    const t = t0 + k / (4.0 * fps);
    const withNormals = k % 4 === 0;
    try {
      d.evaluate(t, p, withNormals ? q : undefined);
      out.push(withNormals ? `${fnv(p)}/${fnv(q)}` : fnv(p));
    } catch (e) {
      out.push(e.result || String(e));
    }
  }
  return out;
}
