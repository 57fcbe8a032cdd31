/* SPDX-License-Identifier: GPL-3.0-or-later */
// Validates .glb/.gltf files with the Khronos glTF validator (npm package gltf-validator).
// Usage: node tests/gltf_validate.js [--strict] FILE...   exit 1 when any file has an error
// (with --strict: an error or a warning).
// NODE_PATH must point at the node_modules holding gltf-validator (the test setup installs it).
const fs = require('fs');
const validator = require('gltf-validator');
(async () => {
  let failed = 0;
  const strict = process.argv[2] === '--strict';
  for (const file of process.argv.slice(strict ? 3 : 2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {maxIssues: 50});
    const n = report.issues;
    console.log(`${file}: ${n.numErrors} errors, ${n.numWarnings} warnings, ${n.numInfos} infos, ${n.numHints} hints`);
    for (const m of n.messages) if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code}: ${m.message} (${m.pointer || m.offset || ''})`);
    if (n.numErrors > 0 || (strict && n.numWarnings > 0)) failed = 1;
  }
  process.exit(failed);
})().catch(e => { console.error(e); process.exit(2); });
