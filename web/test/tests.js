// The browser side of web/test/run.mjs: each export runs in the page and returns plain
// data that run.mjs checks against the C API's reference (capi_hash.c).
import { loadPdeanim, PdeanimError, RESULT_NAMES } from '../src/pdeanim.js';
import { sampleHashes } from './samples.js';

async function bytesOf(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return new Uint8Array(await r.arrayBuffer());
}

// The runtime's version string.
export async function version() {
  return (await loadPdeanim()).version;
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
      const a = rt.open(bytes, { decodeAll: true });
      row.decodeAllSamples = sampleHashes(a);
      a.close();
    } catch (e) {
      row.error = e instanceof PdeanimError ? e.result : `non-PdeanimError ${e}`;
    }
    out.push(row);
  }
  return out;
}

// prepare(t) + evaluateRange over 1, 3 and 7 ranges against evaluate(t), byte for byte, at
// frame times and between them; bytes outside a range must stay as they were. Also the
// failures: a range beyond the vertices, a t that is not prepared (its segment not loaded).
export async function ranges(urls) {
  const rt = await loadPdeanim();
  const out = { files: 0, poses: 0, problems: [], beyond: null, unprepared: null };
  for (const url of urls) {
    const d = rt.open(await bytesOf(url));
    try {
      const v = d.vertexCount, n = 3 * v, whole = new Float32Array(n), got = new Float32Array(n);
      const wholeBytes = new Uint8Array(whole.buffer), gotBytes = new Uint8Array(got.buffer);
      const span = d.timeEnd - d.timeStart;
      for (const f of [0, 0.13, 0.5, 0.77, 1]) {
        const t = d.timeStart + f * span;
        d.evaluate(t, whole);
        for (const parts of [1, 3, 7]) {
          d.prepare(t);
          new Uint32Array(got.buffer).fill(0xa5a5a5a5);
          for (let r = 0; r < parts; ++r) {
            const b = Math.floor((v * r) / parts), e = Math.floor((v * (r + 1)) / parts);
            const before = gotBytes.slice();
            d.evaluateRange(t, b, e - b, got);
            for (let k = 0; k < gotBytes.length; ++k) {
              const vertex = Math.floor(k / 12);
              if ((vertex < b || vertex >= e) && gotBytes[k] !== before[k]) {
                out.problems.push(`${url} t ${t}: byte ${k} outside [${b}, ${e}) written`);
                break;
              }
            }
          }
          const diff = wholeBytes.findIndex((x, k) => x !== gotBytes[k]);
          if (diff >= 0) out.problems.push(`${url} t ${t}, ${parts} ranges: byte ${diff} differs from evaluate`);
          out.poses++;
        }
      }
      out.files++;
      if (out.beyond === null) {
        try { d.evaluateRange(d.timeStart, v, 1, got); out.beyond = 'no error'; } catch (e) { out.beyond = e.result; }
      }
      if (out.unprepared === null && d.segmentCount > 1) {
        // The handle holds the segment of the last t prepared (the end): the start's is not loaded.
        d.prepare(d.timeEnd);
        try { d.evaluateRange(d.timeStart, 0, v, got); out.unprepared = 'no error'; } catch (e) { out.unprepared = e.result; }
      }
    } catch (e) {
      out.problems.push(`${url}: ${e instanceof PdeanimError ? `${e.result} ${e.message}` : e}`);
    } finally {
      d.close();
    }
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

// The GLTFLoader plugin on a `decode --embed` .glb: the players it makes, their positions
// at the sample times (explicit update(t)), and an AnimationMixer driving them.
export async function gltfPlugin(url) {
  const THREE = await import('three');
  const { GLTFLoader } = await import('three/addons/loaders/GLTFLoader.js');
  const { PdeanimGLTFPlugin, syncPdeanim } = await import('../src/three/index.js');
  const loader = new GLTFLoader();
  loader.register((parser) => new PdeanimGLTFPlugin(parser));
  const gltf = await loader.loadAsync(url);
  const players = gltf.userData.pdeanimPlayers;
  const out = { url, players: players.length, errors: gltf.userData.pdeanimErrors.map(String) };
  if (players.length !== 1) return out;
  const p = players[0], d = p.decoder, mesh = p.mesh;
  out.morphLeft = Object.keys(mesh.geometry.morphAttributes).length + (mesh.morphTargetInfluences ? 1 : 0);
  out.vertices = mesh.geometry.getAttribute('position').count;
  out.hasNormals = !!p.normals;
  // Explicit update(t): the attribute's bytes at each sample time, hashed like capi_hash.c.
  const { fnv } = await import('./samples.js');
  out.samples = [];
  const frames = d.sourceFrames, fps = d.sourceFps, t0 = d.timeStart;
  for (let k = -1; k <= 4 * frames + 1; ++k) {
    const t = t0 + k / (4.0 * fps);
    p.update(t);
    const pos = mesh.geometry.getAttribute('position').array;
    out.samples.push(k % 4 === 0 && p.normals ? `${fnv(pos)}/${fnv(mesh.geometry.getAttribute('normal').array)}` : fnv(pos));
  }
  // AnimationMixer: the clip of the extension's animation moves pdeanimTime; sync() shows
  // the pose at exactly that time.
  const clip = gltf.animations[0];
  out.clipDuration = clip.duration;
  out.morphTracks = clip.tracks.filter((t) => t.name.endsWith('.morphTargetInfluences')).length;
  const mixer = new THREE.AnimationMixer(gltf.scene);
  mixer.clipAction(clip).play();
  out.mixer = [];
  const ref = new Float32Array(3 * d.vertexCount);
  for (const tau of [0.1, 0.2501, 0.37]) {
    mixer.setTime(tau * (d.timeEnd - d.timeStart) + d.timeStart);
    syncPdeanim(gltf.scene);
    d.evaluate(mesh.pdeanimTime, ref);
    out.mixer.push({ want: tau * (d.timeEnd - d.timeStart) + d.timeStart, got: mesh.pdeanimTime,
      same: fnv(ref) === fnv(mesh.geometry.getAttribute('position').array) });
  }
  return out;
}

// The standalone loader on a plain .pdeanim file: counts and the first pose.
export async function standaloneLoader(url) {
  const { PdeanimLoader } = await import('../src/three/index.js');
  const { fnv } = await import('./samples.js');
  const { mesh, player, clip } = await new PdeanimLoader().loadAsync(url);
  player.update(player.timeStart + 1 / (4 * player.decoder.sourceFps));
  return { vertices: mesh.geometry.getAttribute('position').count, indices: mesh.geometry.index.count,
    duration: clip.duration, hash: fnv(mesh.geometry.getAttribute('position').array) };
}

// Renders a .glb (SwiftShader WebGL 2) at time t into the page's canvas and counts the
// pixels that differ from the background.
export async function render(url, t) {
  const THREE = await import('three');
  const { GLTFLoader } = await import('three/addons/loaders/GLTFLoader.js');
  const { PdeanimGLTFPlugin } = await import('../src/three/index.js');
  const canvas = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  const gl = renderer.getContext();
  const info = { webgl2: typeof WebGL2RenderingContext !== 'undefined' && gl instanceof WebGL2RenderingContext,
    renderer: gl.getParameter(gl.RENDERER) };
  renderer.setClearColor(0xffffff, 1);
  const loader = new GLTFLoader();
  loader.register((parser) => new PdeanimGLTFPlugin(parser));
  const gltf = await loader.loadAsync(url);
  const player = gltf.userData.pdeanimPlayers[0];
  player.update(t);
  const scene = new THREE.Scene();
  scene.add(gltf.scene);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.2));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(1, 2, 1.5);
  scene.add(sun);
  gltf.scene.traverse((o) => { if (o.isMesh) o.material.side = THREE.DoubleSide; });
  const geometry = player.mesh.geometry;
  geometry.computeBoundingSphere();
  const s = geometry.boundingSphere;
  const camera = new THREE.PerspectiveCamera(40, canvas.width / canvas.height, s.radius / 100, s.radius * 100);
  camera.position.copy(s.center).add(new THREE.Vector3(0.9, 0.8, 1.6).normalize().multiplyScalar(s.radius * 3.0));
  camera.lookAt(s.center);
  renderer.render(scene, camera);
  const px = new Uint8Array(canvas.width * canvas.height * 4);
  gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
  let covered = 0;
  for (let i = 0; i < px.length; i += 4) if (px[i] < 250 || px[i + 1] < 250 || px[i + 2] < 250) covered++;
  info.covered = covered / (canvas.width * canvas.height);
  return info;
}

// XXH32 with seed 0 (the chunk checksum, format §6), to damage a payload and still pass
// the checksum: the damage then reaches the payload decoders, zstd and the evaluation.
const P1 = 2654435761, P2 = 2246822519, P3 = 3266489917, P4 = 668265263, P5 = 374761393;
export function xxh32(b) {
  const len = b.length, mul = Math.imul;
  const rd = (i) => (b[i] | (b[i + 1] << 8) | (b[i + 2] << 16) | (b[i + 3] << 24)) >>> 0;
  const rotl = (x, r) => ((x << r) | (x >>> (32 - r))) >>> 0;
  const round = (v, x) => mul(rotl((v + mul(x, P2)) >>> 0, 13), P1) >>> 0;
  let i = 0, h;
  if (len >= 16) {
    let v1 = (P1 + P2) >>> 0, v2 = P2, v3 = 0, v4 = (0 - P1) >>> 0;
    for (; i + 16 <= len; i += 16) {
      v1 = round(v1, rd(i)); v2 = round(v2, rd(i + 4)); v3 = round(v3, rd(i + 8)); v4 = round(v4, rd(i + 12));
    }
    h = (rotl(v1, 1) + rotl(v2, 7) + rotl(v3, 12) + rotl(v4, 18)) >>> 0;
  } else {
    h = P5;
  }
  h = (h + len) >>> 0;
  for (; i + 4 <= len; i += 4) h = mul(rotl((h + mul(rd(i), P3)) >>> 0, 17), P4) >>> 0;
  for (; i < len; ++i) h = mul(rotl((h + mul(b[i], P5)) >>> 0, 11), P1) >>> 0;
  h = (h ^ (h >>> 15)) >>> 0; h = mul(h, P2) >>> 0;
  h = (h ^ (h >>> 13)) >>> 0; h = mul(h, P3) >>> 0;
  return (h ^ (h >>> 16)) >>> 0;
}

// The chunks of a file (format §4, §6): offset, stored size; null if the walk fails.
function chunksOf(bytes) {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const out = [];
  for (let at = 16; at + 20 <= bytes.length - 24;) {
    const stored = dv.getUint32(at + 8, true);
    if (at + 20 + stored > bytes.length - 24) return null;
    out.push({ at, stored, sum: dv.getUint32(at + 16 + stored, true) });
    at += 20 + stored;
  }
  return out;
}

// Payload bytes changed and the chunk checksum recomputed: each file must open or throw a
// PdeanimError, and evaluate (with normals) to finite positions or throw one.
export async function damagedPayloads(urls, perFile = 80) {
  const rt = await loadPdeanim();
  const names = new Set(RESULT_NAMES);
  const tally = { cases: 0, openErrors: 0, evalErrors: 0, clean: 0, results: {}, problems: [] };
  for (const url of urls) {
    const bytes = await bytesOf(url);
    const chunks = chunksOf(bytes);
    if (!chunks || !chunks.length) { tally.problems.push(`${url}: cannot walk its chunks`); continue; }
    if (chunks.some((c) => xxh32(bytes.subarray(c.at, c.at + 16 + c.stored)) !== c.sum)) {
      tally.problems.push(`${url}: xxh32 disagrees with a chunk checksum`);
      continue;
    }
    const rnd = lcg(bytes.length * 7 + 1);
    for (let k = 0; k < perFile; ++k) {
      const b = bytes.slice();
      const c = chunks[rnd() % chunks.length];
      if (c.stored === 0) continue;
      const n = 1 + (rnd() % 3);
      for (let j = 0; j < n; ++j) b[c.at + 16 + (rnd() % c.stored)] ^= 1 + (rnd() % 255);
      new DataView(b.buffer).setUint32(c.at + 16 + c.stored, xxh32(b.subarray(c.at, c.at + 16 + c.stored)), true);
      tally.cases++;
      let d;
      try {
        d = rt.open(b);
      } catch (e) {
        if (!(e instanceof PdeanimError) || !names.has(e.result)) tally.problems.push(`${url} case ${k}: open threw ${e}`);
        else { tally.openErrors++; tally.results[e.result] = (tally.results[e.result] || 0) + 1; }
        continue;
      }
      let failed = false;
      try {
        const m = 3 * d.vertexCount, p = new Float32Array(m), q = new Float32Array(m);
        for (const f of [0, 0.37, 1]) {
          try {
            d.evaluate(d.timeStart + f * (d.timeEnd - d.timeStart), p, q);
            for (let i = 0; i < m; ++i) if (!Number.isFinite(p[i])) { tally.problems.push(`${url} case ${k}: non-finite`); break; }
          } catch (e) {
            if (!(e instanceof PdeanimError) || !names.has(e.result)) tally.problems.push(`${url} case ${k}: evaluate threw ${e}`);
            else { failed = true; tally.results[e.result] = (tally.results[e.result] || 0) + 1; }
          }
        }
      } finally {
        d.close();
      }
      if (failed) tally.evalErrors++; else tally.clean++;
    }
  }
  // Every damaged chunk carries a correct checksum, so none may be refused for it.
  if (tally.results.ChecksumMismatch) tally.problems.push(`${tally.results.ChecksumMismatch} ChecksumMismatch: the damage did not reach the payloads`);
  return tally;
}
