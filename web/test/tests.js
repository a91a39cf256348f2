// The browser side of web/test/run.mjs: each export runs in the page and returns plain
// data that run.mjs checks against the C API's reference (capi_hash.c).
import { loadPdeanim, PdeanimError, RESULT_NAMES } from '../src/pdeanim.js';
import { sampleHashes } from './samples.js';

async function bytesOf(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return new Uint8Array(await r.arrayBuffer());
}

// Counts, time range and the sample hashes of every file, opened from bytes and fed as a
// stream in pieces of `piece` bytes.
export async function wasmHashes(urls, piece = 97) {
  const rt = await loadPdeanim();
  const out = [];
  for (const url of urls) {
    const bytes = await bytesOf(url);
    const row = { url };
    try {
      const d = rt.open(bytes);
      Object.assign(row, { vertices: d.vertexCount, triangles: d.triangleCount, segments: d.segmentCount,
        frames: d.sourceFrames, fps: d.sourceFps, t0: d.timeStart, t1: d.timeEnd, samples: sampleHashes(d),
        trianglesLength: d.triangles().length });
      d.close();
      const s = rt.createStream();
      for (let i = 0; i < bytes.length; i += piece) s.feed(bytes.subarray(i, i + piece));
      row.streamDone = s.done;
      row.streamSamples = sampleHashes(s);
      s.close();
    } catch (e) {
      row.error = e instanceof PdeanimError ? e.result : `non-PdeanimError ${e}`;
    }
    out.push(row);
  }
  return out;
}

// A small deterministic generator, so that the damaged files are the same on every run.
function lcg(seed) {
  let s = seed >>> 0;
  return () => (s = (Math.imul(s, 1664525) + 1013904223) >>> 0);
}

// Damaged copies of each file (truncated at many lengths, single bytes changed, a
// stretch of garbage): each must open or throw a PdeanimError with a C API result name,
// and an opened one must evaluate or throw one, with finite positions; never another
// exception, a hang or a crash of the page.
export async function damaged(urls, perFile = 60) {
  const rt = await loadPdeanim();
  const names = new Set(RESULT_NAMES);
  const tally = { cases: 0, openErrors: 0, evalErrors: 0, clean: 0, results: {}, problems: [] };
  const note = (r) => { tally.results[r] = (tally.results[r] || 0) + 1; };
  const tryBytes = (label, b) => {
    tally.cases++;
    let d = null;
    try {
      d = rt.open(b);
    } catch (e) {
      if (!(e instanceof PdeanimError) || !names.has(e.result)) tally.problems.push(`${label}: open threw ${e}`);
      else { tally.openErrors++; note(e.result); }
      return;
    }
    try {
      const n = 3 * d.vertexCount, p = new Float32Array(n), q = new Float32Array(n);
      let failed = false;
      for (const f of [0, 0.3, 0.5, 0.999, 1]) {
        const t = d.timeStart + f * (d.timeEnd - d.timeStart);
        try {
          d.evaluate(t, p, f === 0.5 ? q : undefined);
          for (let i = 0; i < n; ++i) if (!Number.isFinite(p[i])) { tally.problems.push(`${label}: non-finite at ${t}`); break; }
        } catch (e) {
          if (!(e instanceof PdeanimError) || !names.has(e.result)) tally.problems.push(`${label}: evaluate threw ${e}`);
          else { failed = true; note(e.result); }
        }
      }
      if (failed) tally.evalErrors++; else tally.clean++;
    } finally {
      d.close();
    }
  };
  for (const url of urls) {
    const bytes = await bytesOf(url);
    const rnd = lcg(bytes.length);
    tryBytes(`${url} empty`, new Uint8Array(0));
    for (let i = 0; i < perFile; ++i) {
      const cut = rnd() % bytes.length;
      tryBytes(`${url} cut ${cut}`, bytes.slice(0, cut));
      const flip = bytes.slice();
      const at = rnd() % bytes.length;
      flip[at] ^= 1 + (rnd() % 255);
      tryBytes(`${url} byte ${at}`, flip);
    }
    const junk = bytes.slice();
    const from = rnd() % bytes.length;
    for (let i = from; i < Math.min(bytes.length, from + 64); ++i) junk[i] = rnd() & 255;
    tryBytes(`${url} garbage at ${from}`, junk);
    // A damaged stream: the first error is sticky, later pieces give it again.
    const s = rt.createStream();
    const bad = bytes.slice();
    bad[0] ^= 0xff;
    let first = null, again = null;
    try { s.feed(bad.subarray(0, 64)); } catch (e) { first = e.result; }
    try { s.feed(bad.subarray(64)); } catch (e) { again = e.result; }
    s.close();
    if (!first || first !== again) tally.problems.push(`${url}: damaged stream gave ${first} then ${again}`);
    else { tally.cases++; note(first); }
  }
  // Misuse of the API is an error too.
  const d = rt.open(await bytesOf(urls[0]));
  const checks = [
    () => d.evaluate(NaN, new Float32Array(3 * d.vertexCount)),
    () => d.evaluate(0, new Float32Array(1)),
    () => d.setTimePolicy('bounce'),
  ];
  tally.misuse = [];
  for (const c of checks) {
    try { c(); tally.misuse.push('no error'); } catch (e) { tally.misuse.push(e instanceof PdeanimError ? e.result : String(e)); }
  }
  d.close();
  try { d.evaluate(0, new Float32Array(3)); tally.misuse.push('no error'); } catch (e) { tally.misuse.push(e.result); }
  return tally;
}
