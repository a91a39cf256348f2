#!/usr/bin/env node
// Validates .glb/.gltf files with the Khronos glTF-Validator (npm gltf-validator) and
// prints one JSON line per file, in order:
//   {"file":F,"errors":N,"warnings":N,"infos":N,"hints":N,"messages":[...]}
// (messages: the errors and warnings, at most 20). Exit 0 when every report was made
// (whatever they say), 1 if the validator could not run.
// The package is looked up in $PDEANIM_NODE_TOOLS/node_modules (default:
// build/node_tools/node_modules next to this script's repository; scripts/deps.sh
// installs it there).
'use strict';
const fs = require('fs');
const path = require('path');
const dir = process.env.PDEANIM_NODE_TOOLS || path.join(__dirname, '..', 'build', 'node_tools');
let validator;
try {
  validator = require(path.join(dir, 'node_modules', 'gltf-validator'));
} catch (e) {
  console.error('gltf_validate: npm package gltf-validator not found under ' + dir + ' (run scripts/deps.sh)');
  process.exit(1);
}
const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: gltf_validate.cjs FILE.glb|FILE.gltf...');
  process.exit(2);
}
async function validate(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
  });
  const i = report.issues;
  const messages = i.messages.filter((m) => m.severity <= 1).slice(0, 20)
    .map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer, message: m.message }));
  console.log(JSON.stringify({ file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos,
                               hints: i.numHints, messages }));
}
(async () => {
  for (const f of files) await validate(f);
})().catch((e) => {
  console.error('gltf_validate: ' + e);
  process.exit(1);
});
