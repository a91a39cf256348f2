// The browser tests (ctest `web_browser`, label web): makes small files with the CLI,
// takes the C API's reference from pdeanim_capi_hash, serves the repository, and runs
// web/test/tests.js in headless chromium. Fails (exit 1) on any difference, on a missing
// browser or tool, and on a page that crashes or hangs.
// usage: node web/test/run.mjs --pdeanim BIN --capi-hash BIN --work DIR [--screenshot PNG]
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { serve, REPO_ROOT } from './server.mjs';
import { launch } from './browser.mjs';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const k of ['pdeanim', 'capi-hash', 'work'])
  if (!args[k]) { console.error(`usage: run.mjs --pdeanim BIN --capi-hash BIN --work DIR [--screenshot PNG]`); process.exit(2); }
if (!fs.existsSync(path.join(REPO_ROOT, 'web/dist/pdeanim_wasm.wasm'))) {
  console.error('web/dist/pdeanim_wasm.wasm is missing: run web/build.sh');
  process.exit(1);
}

const work = path.resolve(args.work);
fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
const run = (bin, a) => execFileSync(bin, a, { stdio: ['ignore', 'pipe', 'inherit'] }).toString();
const cli = (...a) => run(args.pdeanim, a);

// Encoder-written files of both families, small: a PBD cloth and a rigid-parts motion.
cli('simulate', '--scene', 'cloth', '--resolution', '8', '--frames', '24', '--out-dir', `${work}/cloth_src`);
cli('encode', '--mesh', `${work}/cloth_src/mesh.obj`, '--cache', `${work}/cloth_src/anim.pc2`, '-o', `${work}/cloth.pdeanim`,
  '--max-segment', '10', '--quiet');
cli('simulate', '--motion', 'rigid', '--rings', '13', '--sides', '6', '--frames', '30', '--out-dir', `${work}/rigid_src`);
cli('encode', '--mesh', `${work}/rigid_src/mesh.obj`, '--cache', `${work}/rigid_src/anim.pc2`, '-o', `${work}/rigid.pdeanim`,
  '--quiet');
cli('simulate', '--motion', 'twist', '--rings', '17', '--sides', '8', '--frames', '40', '--out-dir', `${work}/twist_src`);
cli('encode', '--mesh', `${work}/twist_src/mesh.obj`, '--cache', `${work}/twist_src/anim.pc2`, '-o', `${work}/twist.pdeanim`,
  '--max-segment', '12', '--quiet');
const encoded = ['cloth', 'rigid', 'twist'].map((n) => `${work}/${n}.pdeanim`);
// The PDEANIM_mesh_animation scenes: mesh + extension, and with fallback morph targets.
cli('decode', `${work}/cloth.pdeanim`, '-o', `${work}/cloth.glb`, '--embed');
cli('decode', `${work}/rigid.pdeanim`, '-o', `${work}/rigid_fallback.glb`, '--embed', '--fallback');
const scenes = ['cloth.glb', 'rigid_fallback.glb'].map((n) => `${work}/${n}`);
const golden = [];
for (const v of fs.readdirSync(path.join(REPO_ROOT, 'tests/data')).sort())
  for (const f of fs.readdirSync(path.join(REPO_ROOT, 'tests/data', v)).sort())
    if (f.endsWith('.pdeanim')) golden.push(path.join(REPO_ROOT, 'tests/data', v, f));
const files = [...golden, ...encoded];
const urlOf = (f) => f.startsWith(work + path.sep) ? `/work/${path.relative(work, f)}` : `/${path.relative(REPO_ROOT, f)}`;

const ref = new Map();
for (const line of run(args['capi-hash'], files).trim().split('\n')) {
  const r = JSON.parse(line);
  ref.set(r.file, r);
}

let failures = 0;
const fail = (msg) => { failures++; console.log(`FAIL ${msg}`); };
const ok = (msg) => console.log(`ok   ${msg}`);

// --embed's usage errors: exit 2, one line on stderr, nothing written.
for (const bad of [['-o', `${work}/x.pc2`, '--embed'], ['-o', `${work}/x.glb`, '--fallback'],
  ['-o', `${work}/x.glb`, '--embed', '--gltf-compress']]) {
  let code = 0;
  try { execFileSync(args.pdeanim, ['decode', encoded[0], ...bad], { stdio: 'pipe' }); } catch (e) { code = e.status; }
  if (code !== 2 || fs.existsSync(bad[1])) fail(`decode ${bad.join(' ')}: exit ${code}, output ${fs.existsSync(bad[1]) ? 'written' : 'absent'}`);
  else ok(`decode ${bad.slice(2).join(' ')} ${path.extname(bad[1])}: usage error, nothing written`);
}

// The bufferView holds the .pdeanim byte for byte.
{
  const glb = fs.readFileSync(scenes[0]);
  const jlen = glb.readUInt32LE(12), j = JSON.parse(glb.subarray(20, 20 + jlen).toString());
  const ext = j.meshes[0].primitives[0].extensions.PDEANIM_mesh_animation, v = j.bufferViews[ext.bufferView];
  const bin = glb.subarray(20 + jlen + 8);
  if (!bin.subarray(v.byteOffset, v.byteOffset + v.byteLength).equals(fs.readFileSync(encoded[0])) ||
      !(j.extensionsUsed || []).includes('PDEANIM_mesh_animation') || (j.extensionsRequired || []).length)
    fail('cloth.glb: the extension\'s bufferView is not the .pdeanim file, or the extension is not used / is required');
  else ok(`cloth.glb: bufferView ${ext.bufferView} = cloth.pdeanim (${v.byteLength} bytes), extensionsUsed, not required`);
}

// The Khronos glTF-Validator accepts the scenes: no error, no warning.
if (args.validator) {
  for (const line of run(process.execPath, [args.validator, ...scenes]).trim().split('\n')) {
    const r = JSON.parse(line);
    if (r.errors || r.warnings) fail(`validator: ${path.basename(r.file)}: ${JSON.stringify(r.messages)}`);
    else ok(`validator: ${path.basename(r.file)}: 0 errors, 0 warnings (${r.infos} infos)`);
  }
}

const server = await serve({ work });
const base = `http://127.0.0.1:${server.address().port}`;
const browser = await launch();
let crashed = null;
try {
  const page = await browser.newPage();
  page.on('error', (e) => { crashed = `page crashed: ${e}`; });
  page.on('pageerror', (e) => console.log(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') console.log(`console: ${m.text()}`); });
  page.setDefaultTimeout(120000);
  await page.goto(`${base}/web/test/index.html`);
  await page.waitForFunction('window.pdeanimTestsReady === true');
  const call = (fn, ...a) => Promise.race([
    page.evaluate(fn, ...a),
    new Promise((_, rej) => setTimeout(() => rej(new Error(`timed out (hang?) in ${fn}`)), 300000)),
  ]);

  // 1. Bit for bit with the C API: every golden file, the encoder-written files, at every
  // source frame and three times between frames, from bytes and from a stream.
  const rows = await call((urls) => window.pdeanimTests.wasmHashes(urls), files.map(urlOf));
  for (let i = 0; i < files.length; ++i) {
    const f = files[i], r = ref.get(f), w = rows[i], name = path.relative(REPO_ROOT, f).startsWith('..') ? path.basename(f) : path.relative(REPO_ROOT, f);
    if (r.error || w.error) {
      if (r.error !== w.error) fail(`${name}: C API ${r.error || 'opens'}, wasm ${w.error || 'opens'}`);
      else ok(`${name}: both ${r.error}`);
      continue;
    }
    const fields = ['vertices', 'triangles', 'segments', 'frames', 'fps', 't0', 't1'];
    const bad = fields.filter((k) => r[k] !== w[k]);
    if (bad.length) { fail(`${name}: ${bad.map((k) => `${k} ${r[k]} vs ${w[k]}`).join(', ')}`); continue; }
    if (w.trianglesLength !== 3 * r.triangles) fail(`${name}: triangles() gave ${w.trianglesLength} indices`);
    const diff = r.samples.findIndex((h, k) => h !== w.samples[k]);
    const sdiff = r.samples.findIndex((h, k) => h !== w.streamSamples[k] || h !== w.decodeAllSamples[k]);
    if (r.samples.length !== w.samples.length || diff >= 0) fail(`${name}: sample ${diff - 1}/4 frame: C API ${r.samples[diff]}, wasm ${w.samples[diff]}`);
    else if (!w.streamDone || sdiff >= 0) fail(`${name}: stream sample ${sdiff}: ${r.samples[sdiff]} vs ${w.streamSamples[sdiff]} (done ${w.streamDone})`);
    else ok(`${name}: ${r.samples.length} times bit for bit (bytes, stream, decodeAll), ${r.vertices} vertices`);
  }

  // The version the wasm reports is the project's (CMakeLists.txt).
  const projectVersion = /project\(pdeanim VERSION ([0-9.]+)/.exec(fs.readFileSync(path.join(REPO_ROOT, 'CMakeLists.txt'), 'utf8'))[1];
  const wasmVersion = await call(() => window.pdeanimTests.version());
  if (wasmVersion !== projectVersion) fail(`version: wasm ${wasmVersion}, project ${projectVersion}`);
  else ok(`version: ${wasmVersion}`);

  // Engine-scheduled evaluation: prepare(t) + evaluateRange over vertex ranges is evaluate(t).
  const rg = await call((urls) => window.pdeanimTests.ranges(urls), files.map(urlOf));
  if (rg.problems.length) for (const p of rg.problems.slice(0, 10)) fail(`ranges: ${p}`);
  else if (rg.files !== files.length || rg.beyond !== 'InvalidArgument' || (rg.unprepared !== null && rg.unprepared !== 'NotAvailable'))
    fail(`ranges: ${rg.files}/${files.length} files, beyond the vertices ${rg.beyond}, unprepared t ${rg.unprepared}`);
  else ok(`ranges: ${rg.poses} poses of ${rg.files} files by 1, 3 and 7 ranges = evaluate byte for byte; beyond: ${rg.beyond}, unprepared: ${rg.unprepared}`);

  // 2. Damaged files: errors with the C API's result names, never anything else.
  const t = await call((urls) => window.pdeanimTests.damaged(urls), [...golden.slice(0, 4), ...encoded].map(urlOf));
  if (t.problems.length) for (const p of t.problems.slice(0, 10)) fail(`damaged: ${p}`);
  else ok(`damaged: ${t.cases} cases, ${t.openErrors} refused at open, ${t.evalErrors} at evaluate, ${t.clean} clean; ${JSON.stringify(t.results)}`);
  const tp = await call((urls) => window.pdeanimTests.damagedPayloads(urls), [...golden, ...encoded].map(urlOf));
  if (tp.problems.length || tp.cases < 100) for (const p of tp.problems.slice(0, 10).concat(tp.cases < 100 ? [`only ${tp.cases} cases`] : [])) fail(`damaged payloads: ${p}`);
  else ok(`damaged payloads, checksums recomputed: ${tp.cases} cases, ${tp.openErrors} refused at open, ${tp.evalErrors} at evaluate, ${tp.clean} evaluate cleanly; ${JSON.stringify(tp.results)}`);
  if (JSON.stringify(t.misuse) !== JSON.stringify(['BadInput', 'InvalidArgument', 'InvalidArgument', 'InvalidArgument']))
    fail(`misuse gave ${JSON.stringify(t.misuse)}`);
  else ok(`misuse: ${t.misuse.join(', ')}`);

  // 3. The GLTFLoader plugin on --embed scenes (without and with fallback morph targets):
  // the positions it shows are the C API's at every sample time; a mixer drives it.
  for (const [glb, src] of [[scenes[0], encoded[0]], [scenes[1], encoded[1]]]) {
    const g = await call((u) => window.pdeanimTests.gltfPlugin(u), urlOf(glb)), r = ref.get(src), name = path.basename(glb);
    if (g.players !== 1) { fail(`${name}: ${g.players} players, errors ${g.errors}`); continue; }
    const diff = r.samples.findIndex((h, k) => h !== g.samples[k]);
    if (g.vertices !== r.vertices || !g.hasNormals) fail(`${name}: ${g.vertices} vertices, normals ${g.hasNormals}`);
    else if (diff >= 0) fail(`${name}: plugin sample ${diff}: C API ${r.samples[diff]}, plugin ${g.samples[diff]}`);
    else ok(`${name}: plugin positions and normals = C API at ${r.samples.length} times`);
    if (g.morphLeft || g.morphTracks) fail(`${name}: fallback morph targets still applied (${g.morphLeft}, ${g.morphTracks} tracks)`);
    if (Math.abs(g.clipDuration - r.t1) > 1e-6) fail(`${name}: clip duration ${g.clipDuration}, file ends at ${r.t1}`);
    const bad = g.mixer.filter((m) => !m.same || Math.abs(m.got - m.want) > 1e-6);
    if (bad.length) fail(`${name}: mixer ${JSON.stringify(bad)}`);
    else ok(`${name}: AnimationMixer drives it (${g.mixer.map((m) => m.got.toFixed(6)).join(', ')} s), clip ${g.clipDuration.toFixed(6)} s`);
  }

  // 4. The standalone loader on a plain .pdeanim.
  const sl = await call((u) => window.pdeanimTests.standaloneLoader(u), urlOf(encoded[2]));
  const rt = ref.get(encoded[2]);
  if (sl.vertices !== rt.vertices || sl.indices !== 3 * rt.triangles || sl.hash !== rt.samples[2] || Math.abs(sl.duration - rt.t1) > 1e-6)
    fail(`PdeanimLoader: ${JSON.stringify(sl)} vs ${rt.vertices} vertices, ${rt.triangles} triangles, ${rt.samples[2]}`);
  else ok(`PdeanimLoader: ${sl.vertices} vertices, ${sl.indices / 3} triangles, pose = C API`);

  // 5. A rendered frame (SwiftShader WebGL 2) is not empty.
  const img = await call((u, t) => window.pdeanimTests.render(u, t), urlOf(scenes[0]), 0.5 * ref.get(encoded[0]).t1);
  if (!img.webgl2 || !(img.covered > 0.02)) fail(`render: ${JSON.stringify(img)}`);
  else ok(`render: WebGL 2 (${img.renderer}), ${(100 * img.covered).toFixed(1)} % of the pixels drawn`);
  if (args.screenshot) await (await page.$('#view')).screenshot({ path: args.screenshot });

  if (crashed) fail(crashed);
} catch (e) {
  fail(String(e && e.stack ? e.stack : e));
} finally {
  await browser.close();
  server.close();
}
console.log(failures ? `${failures} failed` : 'all passed');
process.exit(failures ? 1 : 0);
