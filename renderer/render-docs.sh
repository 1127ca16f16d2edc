#!/bin/sh
# Regenerates docs/renders/ from scenes/: run from the repository root,
#   sh renderer/render-docs.sh
# Each scene is rendered at half its own `width` and `height` (so a 512 x 512 pinhole scene
# gives a 256 x 256 picture and a 1024 x 512 panorama a 512 x 256 one). The summaries go to
# docs/renders/*.json. A scene with one hole takes a second or two; the scenes with several
# (panorama_ring_*, perspective_*, binary_*) take 20 to 60 s each on two cores, and all of them
# together some seven minutes. Animated scenes (`[animation]`) give a GIF movie at their own
# size instead, docs/renders/NAME.gif (their frames are not kept), in seconds to a few minutes.
set -e
cargo build -q --release -p renderer --bin render
out=docs/renders
mkdir -p "$out"
# The first `KEY = N` line of a scene file.
value() {
    awk -F= -v key="$1" '$1 ~ "^[ \t]*" key "[ \t]*$" { gsub(/[ \t]/, "", $2); print $2; exit }' "$2"
}
frames=$(mktemp -d)
trap 'rm -rf "$frames"' EXIT
for scene in scenes/*.toml; do
    name=$(basename "$scene" .toml)
    width=$(value width "$scene")
    height=$(value height "$scene")
    if [ -z "$width" ] || [ -z "$height" ]; then
        echo "$scene: no width and height" >&2
        exit 1
    fi
    if grep -q '^\[animation\]' "$scene"; then
        # Animations are small already: their movie at the scene's own size.
        cargo run -q --release -p renderer --bin render -- "$scene" -o "$frames/$name.png" \
            --summary "$out/$name.json" --movie "$out/$name.gif" --quiet
        continue
    fi
    cargo run -q --release -p renderer --bin render -- "$scene" -o "$out/$name.png" \
        --summary "$out/$name.json" --width $((width / 2)) --height $((height / 2)) --quiet
done
