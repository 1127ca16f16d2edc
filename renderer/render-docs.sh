#!/bin/sh
# Regenerates docs/renders/ from scenes/: run from the repository root,
#   sh renderer/render-docs.sh
# Pinhole scenes at 256 x 256, panoramas at 512 x 256 (the scenes' own sizes are 512 x 512 and
# 1024 x 512; `--width` / `--height` override them). The summaries go to docs/renders/*.json.
set -e
cargo build -q --release -p renderer --bin render
out=docs/renders
mkdir -p "$out"
for scene in scenes/*.toml; do
    name=$(basename "$scene" .toml)
    case "$name" in
        panorama*) size="--width 512 --height 256" ;;
        *) size="--width 256 --height 256" ;;
    esac
    # shellcheck disable=SC2086
    cargo run -q --release -p renderer --bin render -- "$scene" -o "$out/$name.png" \
        --summary "$out/$name.json" $size --quiet
done
