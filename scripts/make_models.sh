#!/bin/sh
# Derives the glTF variants of tests/data/models/ with gltf-transform and checks every file with
# the Khronos glTF validator. Needs Node.js and, once:
#   npm install @gltf-transform/cli gltf-validator     (in $NPM, default /tmp/npm)
# Run after scripts/make_models.py (Blender). Prints the validator's counts per file.
set -eu
NPM=${NPM:-/tmp/npm}
T="$NPM/node_modules/.bin/gltf-transform"
cd "$(dirname "$0")/../tests/data/models"
"$T" quantize flower.glb flower_quantized.glb
"$T" webp card.glb card_webp.glb
"$T" meshopt flower.glb flower_meshopt.glb
"$T" draco flower.glb flower_draco.glb
for f in *.glb; do
  node -e '
    const v = require(process.argv[1] + "/node_modules/gltf-validator");
    const fs = require("fs");
    const f = process.argv[2];
    v.validateBytes(new Uint8Array(fs.readFileSync(f))).then(r => {
      const i = r.issues;
      console.log(`${f}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos; required: ${(r.info.extensionsRequired || []).join(", ") || "none"}`);
      if (i.numErrors > 0) process.exitCode = 1;
    });' "$NPM" "$f"
done
