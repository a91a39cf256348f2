#!/usr/bin/env node
// Authors a small morph-target animation with @gltf-transform/core (a glTF library
// outside pdeanim), for the tests' "file written by another tool" case:
//   a 12 x 12 vertex grid split into two primitives (own vertices each), three morph
//   targets (a bump, a tilt and a sparse one that moves 5 vertices of each primitive),
//   CUBICSPLINE weights with 13 keys at 24 fps, and a node transform (translation,
//   rotation, scale) under a translated parent.
// usage: gltf_author.cjs OUT.glb   (package from $PDEANIM_NODE_TOOLS/node_modules)
'use strict';
const path = require('path');
const fs = require('fs');
const dir = process.env.PDEANIM_NODE_TOOLS || path.join(__dirname, '..', 'build', 'node_tools');
let core;
try {
  core = require(path.join(dir, 'node_modules', '@gltf-transform', 'core'));
} catch (e) {
  console.error('gltf_author: npm package @gltf-transform/core not found under ' + dir + ' (run scripts/deps.sh)');
  process.exit(1);
}
const out = process.argv[2];
if (!out) {
  console.error('usage: gltf_author.cjs OUT.glb');
  process.exit(2);
}
const { Document, NodeIO } = core;
const doc = new Document();
const buffer = doc.createBuffer();
const N = 12;
const mesh = doc.createMesh('sheet');
for (const [r0, r1] of [[0, 6], [5, 12]]) {  // rows r0..r1-1; the two halves share row 5's positions
  const rows = r1 - r0;
  const pos = [], bump = [], tilt = [], idx = [];
  for (let r = r0; r < r1; ++r)
    for (let c = 0; c < N; ++c) {
      const x = c / (N - 1), y = r / (N - 1);
      pos.push(x, y, 0);
      bump.push(0, 0, 0.3 * Math.exp(-8 * ((x - 0.5) ** 2 + (y - 0.5) ** 2)));
      tilt.push(0.1 * y, 0, 0.2 * x);
    }
  for (let r = 0; r + 1 < rows; ++r)
    for (let c = 0; c + 1 < N; ++c) {
      const a = r * N + c;
      idx.push(a, a + 1, a + N, a + 1, a + N + 1, a + N);
    }
  const sparse = new Float32Array(pos.length);
  for (let k = 0; k < 5; ++k) sparse.set([0.05 * (k + 1), -0.02 * k, 0.1], 3 * (7 * k + 3));
  const acc = (type, array) => doc.createAccessor().setType(type).setArray(array).setBuffer(buffer);
  const prim = doc.createPrimitive()
    .setAttribute('POSITION', acc('VEC3', new Float32Array(pos)))
    .setIndices(acc('SCALAR', new Uint16Array(idx)));
  prim.addTarget(doc.createPrimitiveTarget().setAttribute('POSITION', acc('VEC3', new Float32Array(bump))));
  prim.addTarget(doc.createPrimitiveTarget().setAttribute('POSITION', acc('VEC3', new Float32Array(tilt))));
  prim.addTarget(doc.createPrimitiveTarget().setAttribute('POSITION', acc('VEC3', sparse).setSparse(true)));
  mesh.addPrimitive(prim);
}
mesh.setWeights([0, 0, 0]);
const node = doc.createNode('sheet_node').setMesh(mesh)
  .setTranslation([0.5, -1, 2]).setRotation([0, 0.3826834, 0, 0.9238795]).setScale([2, 2, 2]);
const root = doc.createNode('root').setTranslation([10, 0, 0]).addChild(node);
doc.createScene('scene').addChild(root);
// CUBICSPLINE: per key in-tangent[3], value[3], out-tangent[3].
const K = 13, times = [], values = [];
for (let k = 0; k < K; ++k) {
  const t = k / 24;
  times.push(t);
  const w = [Math.sin(Math.PI * k / (K - 1)), 0.5 - 0.5 * Math.cos(2 * Math.PI * k / (K - 1)), k % 2];
  const d = [Math.PI / 0.5 * Math.cos(Math.PI * k / (K - 1)), 0, 0];
  values.push(...d, ...w, ...d);
}
const sampler = doc.createAnimationSampler().setInterpolation('CUBICSPLINE')
  .setInput(doc.createAccessor().setType('SCALAR').setArray(new Float32Array(times)).setBuffer(buffer))
  .setOutput(doc.createAccessor().setType('SCALAR').setArray(new Float32Array(values)).setBuffer(buffer));
const channel = doc.createAnimationChannel().setTargetNode(node).setTargetPath('weights').setSampler(sampler);
doc.createAnimation('morph').addSampler(sampler).addChannel(channel);
new NodeIO().writeBinary(doc).then((glb) => {
  fs.writeFileSync(out, glb);
}).catch((e) => {
  console.error('gltf_author: ' + e);
  process.exit(1);
});
