#!/usr/bin/env bash
# OpenGL's fixed-function lighting (Mesa OSMesa) as an oracle for Specula's Gouraud shading.
#
#   SPECULA=/path/to/specula tests/gl_oracle/run.sh
#
# For each scene in scenes/ and each (local_viewer, two_side) configuration it renders the
# scene with OpenGL (gl_reference.c, compiled here with cc) and with Specula
# (`render --backend cpu`, from the TOML scene gl_reference writes), then compares the two
# over the interior pixels (see compare.py) and with `specula diff` over the same pixels.
#
# Environment:
#   SPECULA        the specula binary (default: target/release/specula of this repository)
#   GL_ORACLE_OUT  working folder (default: a new folder under ${TMPDIR:-/tmp}); kept
#   SCENES         scenes that must agree (default: "bowl sheet")
#   KNOWN          scenes that show a known difference, reported only
#                  (default: "bowl_bright bowl_flipped"); each names, on a line
#                  `# explain: OPTIONS`, gl_reference options that remove the difference:
#                  that variant runs too, as SCENE+explain, and must agree
#   CONFIGS        local_viewer/two_side pairs as digits (default: "11 01 10 00"); only
#                  "11" runs while Specula does not know the two [render] keys
#   THRESHOLD      levels of 255 (default 2); ALLOW: the share of interior pixels allowed
#                  over it (default 0) for a scene that must agree
#   CC             C compiler (default cc)
#
# Needs (Debian 12): libosmesa6-dev (bookworm-backports, to match Mesa 25 from backports)
# and libgl-dev (GL/gl.h); python3 (standard library only). Exit 0 when every scene that
# must agree does, 1 when one does not, 77 when OSMesa is missing (skipped), 2 on errors.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
SPECULA="${SPECULA:-$repo/target/release/specula}"
SCENES="${SCENES-bowl sheet}"
KNOWN="${KNOWN-bowl_bright bowl_flipped}"
CONFIGS="${CONFIGS:-11 01 10 00}"
THRESHOLD="${THRESHOLD:-2}"
ALLOW="${ALLOW:-0}"
CC="${CC:-cc}"
out="${GL_ORACLE_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/gl_oracle.XXXXXX")}"
mkdir -p "$out"

[ -x "$SPECULA" ] || { echo "run.sh: no specula binary at $SPECULA (set SPECULA)" >&2; exit 2; }
if [ ! -e /usr/include/GL/osmesa.h ] && ! pkg-config --exists osmesa 2>/dev/null; then
    echo "run.sh: OSMesa not installed; skipped." >&2
    echo "  apt-get install -t bookworm-backports libosmesa6 libosmesa6-dev  (and libgl-dev)" >&2
    exit 77
fi

gl="$out/gl_reference"
"$CC" -O2 -Wall -o "$gl" "$here/gl_reference.c" -lOSMesa -lm

# Does this Specula know [render] local_viewer / two_side yet?
printf '[render]\nlocal_viewer = false\ntwo_side = false\n' > "$out/probe.toml"
if "$SPECULA" info "$out/probe.toml" > /dev/null 2>&1; then
    keys=1
else
    keys=0
    echo "note: $SPECULA refuses [render] local_viewer/two_side: only local_viewer = true," \
        "two_side = true (its fixed behaviour) is compared; the keys are left out of the TOML."
fi

echo "OpenGL: $("$gl" "$here/scenes/bowl.txt" --png "$out/renderer.png" 2>&1 | sed -n 's/^GL_RENDERER: //p')"
echo "Specula: $SPECULA ($("$SPECULA" --version))"
echo "work folder: $out"
echo

failed=0
# Columns: interior pixels (front/back), max difference and share of interior pixels over
# THRESHOLD (levels of 255), RMSE, histogram of differences 0/1/2/3+, the worst pixel,
# specula diff's max over the masked images, vertices whose lit colour exceeds 1.
run_one() { # scene lv ts label known gl-options...
    local scene="$1" lv="$2" ts="$3" label="$4" known="$5"
    shift 5
    local d="$out/$label-lv$lv-ts$ts" line share verdict worst
    mkdir -p "$d"
    "$gl" "$here/scenes/$scene.txt" --local-viewer "$lv" --two-side "$ts" \
        --png "$d/gl.png" --mask "$d/mask.png" --toml "$d/scene.toml" --toml-keys "$keys" \
        "$@" 2> "$d/gl.log"
    "$SPECULA" render "$d/scene.toml" -o "$d/specula.png" --backend cpu > "$d/specula.log" 2>&1
    line="$(python3 "$here/compare.py" "$d/gl.png" "$d/specula.png" "$d/mask.png" "$d/interior" "$THRESHOLD")"
    echo "$line" > "$d/compare.txt"
    "$SPECULA" diff "$d/interior.gl.png" "$d/interior.specula.png" --threshold "$THRESHOLD" \
        --allow 1 --heatmap "$d/heatmap.png" > "$d/diff.txt" 2>&1 || true
    get() { sed -n "s|.*\\b$1=\\([^ ]*\\).*|\\1|p" <<< "$line"; }
    share="$(get "over$THRESHOLD")"
    if python3 -c "import sys; sys.exit(0 if float('$share') <= float('$ALLOW') else 1)"; then
        verdict=agree
    elif [ "$known" = 1 ]; then
        verdict=known
    else
        verdict=DIFFER
        failed=1
    fi
    worst="$(sed -n 's/.*worst_at=\(.*\) coverage_only_gl.*/\1/p' <<< "$line")"
    printf '%-21s %-3s %-3s %-7s %-18s %4s %9s %7s %-22s %s; specula diff: %s; %s\n' \
        "$label" "$lv" "$ts" "$verdict" "$(get interior)($(get front)/$(get back))" \
        "$(get max)" "$share" "$(get rmse)" "$(get hist0/1/2/3+)" "$worst" \
        "$(sed -n 's/^max difference: //p' "$d/diff.txt")" \
        "$(sed -n 's/.*vertex colours above 1: //p' "$d/gl.log" | sed 's/^/vertices over 1: /')"
}

printf '%-21s %-3s %-3s %-7s %-18s %4s %9s %7s %-22s %s\n' scene lv ts verdict \
    "interior(fr/back)" max "over$THRESHOLD" rmse "diff 0/1/2/3+" "worst pixel: gl vs specula"
for scene in $SCENES $KNOWN; do
    known=0
    for k in $KNOWN; do [ "$k" = "$scene" ] && known=1; done
    explain="$(sed -n 's/^# explain: //p' "$here/scenes/$scene.txt")"
    for config in $CONFIGS; do
        lv="${config:0:1}"
        ts="${config:1:1}"
        if [ "$keys" = 0 ] && [ "$config" != 11 ]; then
            printf '%-21s %-3s %-3s %s\n' "$scene" "$lv" "$ts" "skipped (no [render] keys in this Specula)"
            continue
        fi
        run_one "$scene" "$lv" "$ts" "$scene" "$known"
        if [ "$known" = 1 ] && [ -n "$explain" ]; then
            # shellcheck disable=SC2086 # the options are words
            run_one "$scene" "$lv" "$ts" "$scene+explain" 0 $explain
        fi
    done
done

# How much each option changes OpenGL's own image (the scenes have to make it matter).
echo
echo "sensitivity: OpenGL with one option flipped against OpenGL at local_viewer = 1, two_side = 1"
for scene in $SCENES; do
    d="$out/$scene-sensitivity"
    mkdir -p "$d"
    "$gl" "$here/scenes/$scene.txt" --png "$d/11.png" --mask "$d/mask.png" 2> /dev/null
    for config in 01 10; do
        "$gl" "$here/scenes/$scene.txt" --local-viewer "${config:0:1}" --two-side "${config:1:1}" \
            --png "$d/$config.png" 2> /dev/null
        line="$(python3 "$here/compare.py" "$d/11.png" "$d/$config.png" "$d/mask.png" "$d/x$config" "$THRESHOLD")"
        printf '  %-8s lv=%s ts=%s: %s\n' "$scene" "${config:0:1}" "${config:1:1}" \
            "$(cut -d' ' -f4-7 <<< "$line")"
    done
done
exit "$failed"
