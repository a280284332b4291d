#!/usr/bin/env bash
# Generates the beam-like test shapes of the paper's Fig. 5 (a network trained on the box beam
# fixtures/meshes/beam.msh is evaluated on them) into DIR, with fixed names, and prints one
# tab-separated line per shape: name, mesh file, the --fix flags to use, tets, min dihedral (°).
#
# Usage: bash tools/fig5_meshes.sh DIR      (from anywhere; builds the release binary unless
#        DEEPWARP names one)
#
# Every shape spans x ∈ [0, 6] with its axis on y = z = 0.5 (as the training beam), is clamped
# with "x<=0.001", and except "twice thicker" has cross-section area 1 at its unscaled stations
# (the polygon radii are chosen so: pentagon R = sqrt(1 / (2.5 sin 72°)) = 0.6485, the 18-gon
# of the cylinder R = sqrt(1 / (9 sin 20°)) = 0.5700). "Two ends fixed" needs no new geometry:
# it is the training beam itself with both end faces clamped.
set -euo pipefail
if [ $# -ne 1 ]; then
  echo "usage: bash tools/fig5_meshes.sh DIR" >&2
  exit 2
fi
OUT=$1
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
if [ -z "${DEEPWARP:-}" ]; then
  (cd "$ROOT" && cargo build --release -q -p deepwarp-cli)
  DEEPWARP="${CARGO_TARGET_DIR:-$ROOT/target}/release/deepwarp"
fi
mkdir -p "$OUT"
BEAM=(beam --size 6,1,1 --cells 27,4,4)
gen() { # NAME ARGS...: write $OUT/NAME.msh
  local name=$1
  shift
  "$DEEPWARP" mesh "$@" -o "$OUT/$name.msh" >/dev/null
}
gen cylinder cylinder --radius 0.5700 --length 6 --layers 24 --rings 3
gen pentagon prism --sides 5 --radius 0.6485 --length 6 --layers 27 --rings 3
gen thicker beam --size 6,2,2 --cells 18,6,6 --origin 0,-0.5,-0.5
for p in smaller-middle bigger-middle smaller-left bigger-left; do
  gen "$p" "${BEAM[@]}" --profile "$p"
done
gen coarse beam --size 6,1,1 --cells 14,2,2

row() { # NAME FILE FIX
  local info
  info=$("$DEEPWARP" mesh info "$2")
  printf '%s\t%s\t%s\t%s\n' "$1" "$2" "$3" \
    "$(python3 -c 'import json,sys; j=json.load(sys.stdin); print("%d\t%.1f" % (j["tets"], j["min_dihedral_deg"]))' <<<"$info")"
}
printf 'name\tmesh\tfix\ttets\tmin_dihedral_deg\n'
for n in cylinder pentagon thicker smaller-middle bigger-middle smaller-left bigger-left coarse; do
  row "$n" "$OUT/$n.msh" '--fix "x<=0.001"'
done
row two-ends-fixed "$ROOT/fixtures/meshes/beam.msh" '--fix "x<=0.001" --fix "x>=5.999"'
