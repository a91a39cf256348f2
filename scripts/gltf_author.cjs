#!/usr/bin/env node
// Authors a small morph-target animation with @gltf-transform/core (a glTF library
// outside pdeanim), for the tests' "file written by another tool" case:
//   a 12 x 12 vertex grid split into two primitives (own vertices each), three morph
//   targets (a bump, a tilt and a sparse one that moves 5 vertices of each primitive),
//   CUBICSPLINE weights with 13 keys at 24 fps, and a node transform (translation,
//   rotation, scale) under a translated parent.
// With --skin instead: a skinned bar (2 x 11 vertices, y from 0 to 1) on two joints
//   (the upper one at y = 0.5, child of the lower), the upper joint turning 90 degrees
//   about z (LINEAR rotation, 9 keys at 30 fps) while the skeleton root moves in x;
//   JOINTS_0 as UNSIGNED_BYTE, WEIGHTS_0 as FLOAT, inverse bind matrices.
// usage: gltf_author.cjs OUT.glb [--skin]   (package from $PDEANIM_NODE_TOOLS/node_modules)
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
if (process.argv[3] === '--skin') {
  const pos = [], joints = [], weights = [], idx = [];
  for (let r = 0; r < 11; ++r)
    for (let c = 0; c < 2; ++c) {
      const y = r / 10;
      pos.push(0.1 * c, y, 0);
      const w1 = Math.min(1, Math.max(0, (y - 0.3) / 0.4));  // 0 below 0.3, 1 above 0.7
      joints.push(0, w1 > 0 ? 1 : 0, 0, 0);
      weights.push(1 - w1, w1, 0, 0);
    }
  for (let r = 0; r < 10; ++r) {
    const a = 2 * r;
    idx.push(a, a + 1, a + 2, a + 1, a + 3, a + 2);
  }
  const acc = (type, array) => doc.createAccessor().setType(type).setArray(array).setBuffer(buffer);
  const prim = doc.createPrimitive()
    .setAttribute('POSITION', acc('VEC3', new Float32Array(pos)))
    .setAttribute('JOINTS_0', acc('VEC4', new Uint8Array(joints)))
    .setAttribute('WEIGHTS_0', acc('VEC4', new Float32Array(weights)))
    .setIndices(acc('SCALAR', new Uint16Array(idx)));
  const mesh = doc.createMesh('bar').addPrimitive(prim);
  const lower = doc.createNode('lower');
  const upper = doc.createNode('upper').setTranslation([0, 0.5, 0]);
  lower.addChild(upper);
  const skeleton = doc.createNode('skeleton').setTranslation([0, 0, 0]).addChild(lower);
  const ibm = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                                1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.5, 0, 1]);
  const skin = doc.createSkin('skin').addJoint(lower).addJoint(upper).setSkeleton(lower)
    .setInverseBindMatrices(acc('MAT4', ibm));
  const bar = doc.createNode('bar_node').setMesh(mesh).setSkin(skin);
  doc.createScene('scene').addChild(skeleton).addChild(bar);
  const K = 9, times = [], rot = [], tr = [];
  for (let k = 0; k < K; ++k) {
    times.push(k / 30);
    const a = (Math.PI / 2) * k / (K - 1);
    rot.push(0, 0, Math.sin(a / 2), Math.cos(a / 2));
    tr.push(0.25 * k / (K - 1), 0, 0);
  }
  const input = acc('SCALAR', new Float32Array(times));
  const rs = doc.createAnimationSampler().setInterpolation('LINEAR').setInput(input).setOutput(acc('VEC4', new Float32Array(rot)));
  const ts = doc.createAnimationSampler().setInterpolation('LINEAR').setInput(input).setOutput(acc('VEC3', new Float32Array(tr)));
  doc.createAnimation('bend').addSampler(rs).addSampler(ts)
    .addChannel(doc.createAnimationChannel().setTargetNode(upper).setTargetPath('rotation').setSampler(rs))
    .addChannel(doc.createAnimationChannel().setTargetNode(skeleton).setTargetPath('translation').setSampler(ts));
  new NodeIO().writeBinary(doc).then((glb) => fs.writeFileSync(out, glb)).catch((e) => {
    console.error('gltf_author: ' + e);
    process.exit(1);
  });
  return;
}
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
