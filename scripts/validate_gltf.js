#!/usr/bin/env node
// Runs the Khronos glTF Validator (npm package gltf-validator, installed into
// scripts/node_modules by scripts/setup.sh) on each file named on the command line: a .glb
// through validateBytes, a .gltf through validateString with its external buffers read from
// beside it. Prints one line of JSON per file: the issue counts and every message (code,
// severity 0 error / 1 warning / 2 info / 3 hint, message, JSON pointer). Exit status 0 when
// no file has an error or a warning, 1 when one has, 2 when a file could not be validated.
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function validate(file) {
    const options = {
        uri: path.basename(file),
        maxIssues: 0, // every issue, not the first 100
        writeTimestamp: false,
        externalResourceFunction: (uri) =>
            fs.promises
                .readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)))
                .then((data) => new Uint8Array(data)),
    };
    const report = file.toLowerCase().endsWith('.gltf')
        ? await validator.validateString(fs.readFileSync(file, 'utf8'), options)
        : await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), options);
    const issues = report.issues;
    return {
        file,
        validatorVersion: report.validatorVersion,
        numErrors: issues.numErrors,
        numWarnings: issues.numWarnings,
        numInfos: issues.numInfos,
        numHints: issues.numHints,
        messages: issues.messages.map((m) => ({
            code: m.code,
            severity: m.severity,
            message: m.message,
            pointer: m.pointer,
        })),
    };
}

async function main() {
    const files = process.argv.slice(2);
    if (files.length === 0) {
        console.error('usage: node scripts/validate_gltf.js FILE.glb|FILE.gltf ...');
        process.exit(2);
    }
    let status = 0;
    for (const file of files) {
        try {
            const result = await validate(file);
            console.log(JSON.stringify(result));
            if (result.numErrors + result.numWarnings > 0) status = Math.max(status, 1);
        } catch (error) {
            console.error(`validate_gltf: ${file}: ${error}`);
            status = 2;
        }
    }
    process.exit(status);
}

main();
