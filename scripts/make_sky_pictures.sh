#!/usr/bin/env bash
# The atmosphere's pictures in docs/images: the park at 06:00, 12:00 and 20:00 on 21 June
# and at 12:00 on 21 December (one 2×2 picture), the default frame, and the default scene
# on a June evening. Needs a release build and ffmpeg.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/sylva
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
k=0
for d in 2026-06-21T06:00 2026-06-21T12:00 2026-06-21T20:00 2026-12-21T12:00; do
  "$bin" render --scene data/scenes/park/park.toml --date "$d" --width 640 --height 360 --out "$tmp/park_$k.png"
  k=$((k + 1))
done
ffmpeg -y -loglevel error -i "$tmp/park_0.png" -i "$tmp/park_1.png" -i "$tmp/park_2.png" -i "$tmp/park_3.png" \
  -filter_complex "xstack=inputs=4:layout=0_0|w0_0|0_h0|w0_h0" docs/images/park_sun_by_date.png
"$bin" render --out docs/images/render.png
"$bin" render --date 2026-06-21T19:45 --out docs/images/render_june_evening.png
