// Measurements in headless chromium (a script, not a test; README "Web"): on every .pdeanim in
// DIR (web/bench/encode_shared.sh writes the 57 shared-scene files), the wasm positions
// against the C API bit for bit; on the files matching --throughput (default 1e-3), decode
// throughput against three's MeshoptDecoder on the same frames (pdeanim decode to morph
// targets, then gltfpack -c: 16-bit quantized, EXT_meshopt_compression) and the time to
// the first frame; the gzip'd sizes of the decoders; the --embed .glb of cloth_drape
// against the .pdeanim plus the static mesh.
// usage: node web/bench/run.mjs --pdeanim BIN --capi-hash BIN --dir DIR [--throughput 1e-3] [--json OUT]
//        [--dist DIR]   (a variant build of web/dist/, e.g. PDEANIM_WASM_OUT of web/build.sh)
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { serve, REPO_ROOT } from '../test/server.mjs';
import { launch } from '../test/browser.mjs';

const args = { throughput: '1e-3' };
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const dir = path.resolve(args.dir);
const run = (bin, a) => execFileSync(bin, a, { stdio: ['ignore', 'pipe', 'inherit'], maxBuffer: 1 << 30 }).toString();
const files = fs.readdirSync(dir).filter((f) => f.endsWith('.pdeanim')).sort().map((f) => path.join(dir, f));
const report = { files: files.length };

// Sizes: each decoder's code as a page loads it, gzip -9.
const gz = (f) => zlib.gzipSync(fs.readFileSync(f), { level: 9 }).length;
const distDir = args.dist ? path.resolve(args.dist) : path.join(REPO_ROOT, 'web/dist');
const three = path.join(REPO_ROOT, 'web/node_modules/three/examples/jsm/libs');
report.sizes = {
  pdeanim: { wasm: gz(path.join(distDir, 'pdeanim_wasm.wasm')), glue: gz(path.join(distDir, 'pdeanim_wasm.js')),
    api: gz(path.join(REPO_ROOT, 'web/src/pdeanim.js')) },
  meshopt: { decoder: gz(path.join(three, 'meshopt_decoder.module.js')) },
  draco: { wasm: gz(path.join(three, 'draco/draco_decoder.wasm')), glue: gz(path.join(three, 'draco/draco_wasm_wrapper.js')) },
};
report.sizes.pdeanim.total = report.sizes.pdeanim.wasm + report.sizes.pdeanim.glue;
report.sizes.draco.total = report.sizes.draco.wasm + report.sizes.draco.glue;
console.log('sizes (gzip -9 bytes):', JSON.stringify(report.sizes));

// The --embed .glb of cloth_drape against the .pdeanim + the static mesh (the same .glb
// without the extension: POSITION, NORMAL, indices, its JSON).
const cloth = files.find((f) => path.basename(f).startsWith('cloth_drape-' + args.throughput));
if (cloth) {
  const work = path.join(dir, 'glb');
  fs.mkdirSync(work, { recursive: true });
  run(args.pdeanim, ['decode', cloth, '-o', `${work}/cloth_embed.glb`, '--embed']);
  run(args.pdeanim, ['decode', cloth, '-o', `${work}/cloth_static.glb`, '--times', '0']);
  const e = fs.statSync(`${work}/cloth_embed.glb`).size, p = fs.statSync(cloth).size, s = fs.statSync(`${work}/cloth_static.glb`).size;
  report.embed = { file: path.basename(cloth), embedGlb: e, pdeanim: p, staticGlb: s, ratio: e / (p + s) };
  console.log('embed:', JSON.stringify(report.embed));
}

// The C API's reference.
const ref = new Map();
for (const line of run(args['capi-hash'], files).trim().split('\n')) {
  const r = JSON.parse(line);
  ref.set(r.file, r);
}

// Morph-target .glbs through gltfpack for the throughput files.
const tfiles = files.filter((f) => path.basename(f).includes('-' + args.throughput + '.'));
const packed = new Map();
for (const f of tfiles) {
  const base = f.replace(/\.pdeanim$/, '');
  if (!fs.existsSync(`${base}.meshopt.glb`)) {
    run(args.pdeanim, ['decode', f, '-o', `${base}.morph.glb`]);
    run('gltfpack', ['-i', `${base}.morph.glb`, '-o', `${base}.meshopt.glb`, '-c']);
    fs.rmSync(`${base}.morph.glb`);
  }
  packed.set(f, `${base}.meshopt.glb`);
}

const server = await serve({ work: dir, dist: args.dist || null });
const base = `http://127.0.0.1:${server.address().port}`;
const browser = await launch();
let mismatches = 0;
try {
  const page = await browser.newPage();
  page.on('console', (m) => { if (m.type() === 'error') console.log(`console: ${m.text()}`); });
  await page.goto(`${base}/web/bench/index.html`);
  await page.waitForFunction('window.pdeanimBenchReady === true');
  const url = (f) => `/work/${path.relative(dir, f)}`;
  report.bitExact = [];
  for (const f of files) {
    const [w] = await page.evaluate((u) => window.pdeanimBench.hashes([u]), url(f));
    const r = ref.get(f);
    const same = !r.error && !w.error && JSON.stringify(r.samples) === JSON.stringify(w.samples) &&
      JSON.stringify(r.samples) === JSON.stringify(w.streamSamples);
    if (!same) mismatches++;
    report.bitExact.push({ file: path.basename(f), vertices: r.vertices, samples: r.samples ? r.samples.length : 0, same });
    console.log(`${same ? 'same' : 'DIFFERENT'} ${path.basename(f)}: ${r.vertices} vertices, ${r.samples ? r.samples.length : 0} times`);
  }
  report.throughput = [];
  for (const f of tfiles) {
    const ff = await page.evaluate((u, w) => window.pdeanimBench.firstFrame(u, w), url(f), '/web/dist/pdeanim_wasm.wasm');
    const pa = await page.evaluate((u) => window.pdeanimBench.pdeanimThroughput(u), url(f));
    const ps = await page.evaluate((u) => window.pdeanimBench.pdeanimThroughput(u, 3, 'stream'), url(f));
    const mo = await page.evaluate((u) => window.pdeanimBench.meshoptThroughput(u), url(packed.get(f)));
    const row = { file: path.basename(f), pdeanimBytes: fs.statSync(f).size, meshoptGlbBytes: fs.statSync(packed.get(f)).size,
      firstFrame: ff, pdeanim: pa, pdeanimStream: ps, meshopt: mo, ratio: pa.vertexFramesPerSecond / mo.vertexFramesPerSecond,
      ratioStream: ps.vertexFramesPerSecond / mo.vertexFramesPerSecond };
    report.throughput.push(row);
    console.log(`${row.file}: pdeanim ${(pa.vertexFramesPerSecond / 1e6).toFixed(1)} M vertex-frames/s, meshopt ${(mo.vertexFramesPerSecond / 1e6).toFixed(1)} (${mo.frames} targets, elements by stride ${JSON.stringify(mo.elementsByStride)}), ratio ${row.ratio.toFixed(3)} (stream handle ${(ps.vertexFramesPerSecond / 1e6).toFixed(1)} M, ${row.ratioStream.toFixed(3)}); first frame ${ff.totalMs.toFixed(1)} ms (module ${ff.moduleMs.toFixed(1)}, open ${ff.openMs.toFixed(1)}, evaluate ${ff.evaluateMs.toFixed(1)})`);
  }
  for (const key of ['ratio', 'ratioStream']) {
    const r = report.throughput.map((x) => x[key]);
    if (!r.length) continue;
    report[key + 'Geomean'] = Math.exp(r.reduce((a, x) => a + Math.log(x), 0) / r.length);
    console.log(`${key} geomean over ${r.length} files: ${report[key + 'Geomean'].toFixed(3)} (min ${Math.min(...r).toFixed(3)}, max ${Math.max(...r).toFixed(3)})`);
  }
} finally {
  await browser.close();
  server.close();
}
console.log(`bit for bit: ${files.length - mismatches} of ${files.length} files`);
if (args.json) fs.writeFileSync(args.json, JSON.stringify(report, null, 1));
process.exit(mismatches ? 1 : 0);
