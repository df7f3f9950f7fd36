#!/usr/bin/env node
// Validates the .glb/.gltf files named on the command line with the Khronos glTF validator
// (npm package gltf-validator, validateBytes) and prints, as one JSON document, each file's
// issue counts (errors, warnings, infos, hints) and its error and warning messages.
// Exit status: 0 when no file has errors, 1 when any has (or cannot be read or parsed),
// 2 on a usage error.
'use strict';

const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

// The most issues one report lists (and counts).
const MAX_ISSUES = 1000;
// Severity codes of the validator's messages.
const SEVERITY = ['error', 'warning', 'info', 'hint'];

async function validateFile(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: MAX_ISSUES,
    // A .glb exported by rwkit is self-contained: any external reference is a failure.
    externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}`)),
  });
  const issues = report.issues;
  return {
    file,
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    hints: issues.numHints,
    truncated: issues.truncated,
    messages: issues.messages
      .filter((m) => m.severity <= 1)
      .map((m) => `${SEVERITY[m.severity]} ${m.code} ${m.pointer || ''}: ${m.message}`),
  };
}

async function main(files) {
  if (files.length === 0) {
    console.error('usage: validate.js FILE.glb...');
    return 2;
  }
  const results = [];
  for (const file of files) {
    try {
      results.push(await validateFile(file));
    } catch (e) {
      results.push({ file, errors: 1, warnings: 0, infos: 0, hints: 0, messages: [`error ${e}`] });
    }
  }
  const errors = results.reduce((n, r) => n + r.errors, 0);
  console.log(JSON.stringify({ validator: validator.version(), errors, files: results }, null, 2));
  return errors > 0 ? 1 : 0;
}

main(process.argv.slice(2)).then((code) => {
  process.exitCode = code;
});
