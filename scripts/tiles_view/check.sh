#!/usr/bin/env bash
# Checks a tileset written by `sylva scene export --tiles DIR` with other tools:
#   scripts/tiles_view/check.sh DIR [OUT_DIR]
# - loaders.gl (@loaders.gl/3d-tiles) reads the tileset and every tile, as a client does;
# - CesiumGS's 3d-tiles-validator, where VALIDATOR names a built checkout of it
#   (github.com/CesiumGS/3d-tiles-validator: `npm install && npx tsc`; it is not on npm);
# - three.js with 3d-tiles-renderer in headless Chromium (Debian's `chromium`) shows it from a
#   walker's eye and from 40 m up: OUT_DIR/walk.png and OUT_DIR/above.png, to look at.
# The npm packages go to $NPM (default /tmp/sylva-tiles-npm), pinned.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
dir="$(cd "$1" && pwd)"
out="${2:-$dir/check}"
mkdir -p "$out"
NPM="${NPM:-/tmp/sylva-tiles-npm}"
if [ ! -d "$NPM/node_modules/3d-tiles-renderer" ]; then
  npm install --prefix "$NPM" --no-audit --no-fund --silent \
    three@0.180.0 3d-tiles-renderer@0.4.17 playwright-core@1.66.0 \
    @loaders.gl/core@4.3.4 @loaders.gl/3d-tiles@4.3.4
fi
echo "loaders.gl: $(node "$here/read_tiles.mjs" "$NPM" "$dir/tileset.json")"
if [ -n "${VALIDATOR:-}" ]; then
  node "$VALIDATOR/build/main.js" -t "$dir/tileset.json" -r "$out/validator.json" >/dev/null
  python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print('3d-tiles-validator:', r['numErrors'], 'errors,', r['numWarnings'], 'warnings,', r['numInfos'], 'infos')" "$out/validator.json"
fi
# A server whose root holds the page, the npm packages and the tileset.
root="$(mktemp -d)"
ln -s "$NPM/node_modules" "$root/node_modules"
mkdir -p "$root/scripts" && ln -s "$here" "$root/scripts/tiles_view"
ln -s "$dir" "$root/tiles"
port=8000
while (echo > /dev/tcp/127.0.0.1/$port) 2>/dev/null; do port=$((port + 1)); done
(cd "$root" && exec python3 -m http.server "$port" --bind 127.0.0.1 >/dev/null 2>&1) &
server=$!
trap 'kill $server; rm -rf "$root"' EXIT
sleep 1
cp "$here/screenshot.mjs" "$NPM/screenshot.mjs"
for view in walk above; do
  echo "$view: $(node "$NPM/screenshot.mjs" "http://127.0.0.1:$port/tiles/tileset.json" "$view" "$out/$view.png" || true)"
done
