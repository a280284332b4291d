#!/usr/bin/env bash
# Regenerates docs/stability.md: builds two training-beam assets — the plain linear modal one
# and the DeepWarp one (stiffness warping + the shipped i8 Neo-Hookean network, the deformation
# damping, which the undamped cases switch off with the rest of the damping, and the period
# and whirl corrections) — and runs
# `deepwarp stress` on each (the long cases at STEPS steps, 10^6 by default), with `--host` on
# the DeepWarp asset so the nonlinear solver's behaviour on the same cases is in the table.
# Usage: bash tools/stability.sh [STEPS]   (from the repository root; builds the release binary)
# Exits non-zero (after writing the document) if any case failed.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p deepwarp-cli
D=${CARGO_TARGET_DIR:-target}/release/deepwarp
STEPS=${1:-1000000}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
MESH=fixtures/meshes/beam.msh
COMMON=(--mesh "$MESH" --young 1e5 --poisson 0.3 --density 1000 --fix "x<=0.001")
"$D" build "${COMMON[@]}" --material neo-hookean --modes 40 --rayleigh 0.1,0.001 \
  --output-nodes surface -o "$W/linear.dwa" --json "$W/build-linear.json" >/dev/null
"$D" build "${COMMON[@]}" --material neo-hookean --modes 40 --rayleigh 0.5,0.001 \
  --output-nodes surface --warping --net fixtures/nets/neo-hookean.i8.dwn --deformation-damping 6 --period-correction 2 --whirl-correction 2 -o "$W/nh.dwa" \
  --json "$W/build-nh.json" >/dev/null
status=0
"$D" stress --asset "$W/linear.dwa" --steps "$STEPS" --json "$W/linear.json" 2>"$W/linear.err" || status=1
"$D" stress --asset "$W/nh.dwa" --steps "$STEPS" --host --json "$W/nh.json" 2>"$W/nh.err" || status=1
cat "$W/linear.err" "$W/nh.err" >&2
# STABILITY_KEEP=DIR keeps the JSON reports.
if [ -n "${STABILITY_KEEP:-}" ]; then cp "$W"/*.json "$STABILITY_KEEP"/; fi
python3 tools/stability_md.py "$STEPS" "$W/linear.json" "$W/nh.json" > docs/stability.md
echo "wrote docs/stability.md"
exit $status
