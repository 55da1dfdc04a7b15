#!/usr/bin/env bash
# Re-renders every docs/images/<name>.png from examples/scenes/<name>.toml with the CPU
# backend, exactly as the test that checks the gallery does. The images in docs/ are
# this script's output.
#
#   examples/render-images.sh                          # uses `specula` on PATH
#   SPECULA=target/release/specula examples/render-images.sh
set -euo pipefail

specula="${SPECULA:-specula}"
# A path to the binary is taken from the caller's folder, before the script moves.
if [[ "$specula" == */* ]]; then
    [[ "$specula" == /* ]] || specula="$PWD/$specula"
    if [[ ! -x "$specula" ]]; then
        echo "SPECULA=$SPECULA: no executable file there" >&2
        exit 1
    fi
elif ! command -v "$specula" >/dev/null; then
    echo "no $specula on PATH; set SPECULA to the binary, e.g. SPECULA=target/release/specula" >&2
    exit 1
fi
cd "$(dirname "${BASH_SOURCE[0]}")/.."

shopt -s nullglob
scenes=(examples/scenes/*.toml)
if ((${#scenes[@]} == 0)); then
    echo "no scenes in examples/scenes" >&2
    exit 1
fi
mkdir -p docs/images
for scene in "${scenes[@]}"; do
    name="$(basename "$scene" .toml)"
    "$specula" render "$scene" -o "docs/images/$name.png" --backend cpu
done
