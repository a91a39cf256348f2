// The demo: loads ?src= (a `pdeanim decode --embed` .glb through the GLTFLoader plugin, or a
// plain .pdeanim through PdeanimLoader), plays it with an AnimationMixer, a slider scrubs
// to any time, and the panel shows the sizes and decode times. README "Web" says how to serve it.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { loadPdeanim } from '../src/pdeanim.js';
import { PdeanimGLTFPlugin, PdeanimLoader, syncPdeanim } from '../src/three/index.js';

const params = new URLSearchParams(location.search);
const src = params.get('src') || '/build/cloth_drape.glb';
const startT = params.has('t') ? Number(params.get('t')) : null;
const canvas = document.getElementById('view');
const info = document.getElementById('info');
const slider = document.getElementById('time');
const label = document.getElementById('t');
const button = document.getElementById('play');

const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setClearColor(0xf4f5f7, 1);
const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x505060, 1.3));
const sun = new THREE.DirectionalLight(0xffffff, 2.2);
sun.position.set(2, 4, 3);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
const controls = new OrbitControls(camera, canvas);

const kb = (n) => `${(n / 1024).toFixed(1)} KB`;
const stats = { evalMs: 0, evals: 0 };

async function main() {
  const t0 = performance.now();
  const response = await fetch(src);
  if (!response.ok) throw new Error(`${src}: HTTP ${response.status} (see README "Web" to make it)`);
  const bytes = new Uint8Array(await response.arrayBuffer());
  const t1 = performance.now();
  const runtime = await loadPdeanim();
  const t2 = performance.now();
  let player, clip, root;
  if (src.endsWith('.pdeanim')) {
    const r = await new PdeanimLoader(undefined, { runtime }).parse(bytes);
    player = r.player; clip = r.clip; root = r.mesh;
  } else {
    const loader = new GLTFLoader();
    loader.register((parser) => new PdeanimGLTFPlugin(parser, { runtime }));
    const gltf = await loader.parseAsync(bytes.buffer, '');
    if (!gltf.userData.pdeanimPlayers.length) throw new Error(`${src}: no PDEANIM_mesh_animation primitive`);
    player = gltf.userData.pdeanimPlayers[0]; clip = gltf.animations[0]; root = gltf.scene;
  }
  const t3 = performance.now();
  scene.add(root);
  root.traverse((o) => { if (o.isMesh) { o.material.side = THREE.DoubleSide; if (o.material.color) o.material.color.set(0x8fa6c8); } });
  // Frame the whole clip: the union of the boxes of a few poses across it.
  const geometry = player.mesh.geometry, box = new THREE.Box3();
  for (let i = 0; i <= 4; ++i) {
    player.update(player.timeStart + (i / 4) * player.duration);
    geometry.computeBoundingBox();
    box.union(geometry.boundingBox);
  }
  const s = box.getBoundingSphere(new THREE.Sphere());
  camera.near = s.radius / 100; camera.far = s.radius * 100; camera.updateProjectionMatrix();
  camera.position.copy(s.center).add(new THREE.Vector3(0.8, 0.7, 1.5).normalize().multiplyScalar(s.radius * 2.4));
  controls.target.copy(s.center);
  controls.update();

  const d = player.decoder;
  const mixer = new THREE.AnimationMixer(root);
  const action = mixer.clipAction(clip);
  action.play();
  slider.min = d.timeStart; slider.max = d.timeEnd; slider.step = 1 / (8 * d.sourceFps);
  let playing = startT === null;
  if (!playing) { action.time = startT; button.textContent = 'play'; }
  button.onclick = () => { playing = !playing; button.textContent = playing ? 'pause' : 'play'; };
  slider.oninput = () => { playing = false; button.textContent = 'play'; action.time = Number(slider.value); };

  const fixed = `${src}\n${src.endsWith('.pdeanim') ? '.pdeanim' : '.glb'} ${kb(bytes.length)}, ` +
    `${d.vertexCount} vertices, ${d.triangleCount} triangles, ${d.sourceFrames} frames at ${d.sourceFps} fps\n` +
    `fetch ${(t1 - t0).toFixed(1)} ms, wasm module ${(t2 - t1).toFixed(1)} ms, load + open ${(t3 - t2).toFixed(1)} ms\n` +
    `decoder holds ${kb(d.memoryBytes)}`;
  const clock = new THREE.Clock();
  function frame() {
    const dt = clock.getDelta();
    mixer.update(playing ? dt : 0);
    const a = performance.now();
    syncPdeanim(root);
    const ms = performance.now() - a;
    if (player.time !== stats.lastT) { stats.evalMs = stats.evals ? 0.9 * stats.evalMs + 0.1 * ms : ms; stats.evals++; stats.lastT = player.time; }
    slider.value = player.time;
    label.textContent = `${player.time.toFixed(3)} s`;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== w * renderer.getPixelRatio() || canvas.height !== h * renderer.getPixelRatio()) {
      renderer.setSize(w, h, false); camera.aspect = w / h; camera.updateProjectionMatrix();
    }
    renderer.render(scene, camera);
    info.textContent = `${fixed}\nevaluate (positions + normals) ${stats.evalMs.toFixed(2)} ms per pose, t = ${player.time.toFixed(4)} s`;
    window.pdeanimDemoFrames = (window.pdeanimDemoFrames || 0) + 1;
    requestAnimationFrame(frame);
  }
  frame();
}

main().catch((e) => { info.textContent = `error: ${e.message}`; console.error(e); window.pdeanimDemoError = String(e); });
