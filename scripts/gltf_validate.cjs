#!/usr/bin/env node
// Validates one .glb/.gltf with the Khronos glTF-Validator (npm gltf-validator) and
// prints one JSON line: {"errors":N,"warnings":N,"infos":N,"hints":N,"messages":[...]}
// (messages: the errors and warnings, at most 20). Exit 0 when the report was made
// (whatever it says), 1 if the validator could not run.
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
const file = process.argv[2];
if (!file) {
  console.error('usage: gltf_validate.cjs FILE.glb|FILE.gltf');
  process.exit(2);
}
const bytes = new Uint8Array(fs.readFileSync(file));
validator
  .validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
  })
  .then((report) => {
    const i = report.issues;
    const messages = i.messages.filter((m) => m.severity <= 1).slice(0, 20)
      .map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer, message: m.message }));
    console.log(JSON.stringify({ errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints,
                                 messages }));
  })
  .catch((e) => {
    console.error('gltf_validate: ' + e);
    process.exit(1);
  });
