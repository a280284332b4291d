#!/usr/bin/env bash
# Regenerates fixtures/golden/eval-golden.json, the committed result the golden test
# (precompute/cli/tests/eval_golden.rs) compares `deepwarp eval` with: the golden scene
# fixtures/scenes/golden-beam.toml with --calibrate-damping and --damping-scale 1.5, so that
# every method and both damping runs are covered. Timings (ms_per_step, speedup_vs_truth,
# wall_seconds, modal_seconds) are dropped: they differ run to run and the test ignores them.
# Usage: bash tools/golden.sh [DEEPWARP]   (from anywhere; DEEPWARP defaults to a release
# build of this checkout). Regenerate only when a change of the numbers is intended, and say
# why in the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ge 1 ]; then
  D=$1
else
  cargo build --release -q -p deepwarp-cli
  D=${CARGO_TARGET_DIR:-target}/release/deepwarp
fi
mkdir -p fixtures/golden
OUT=$(mktemp)
trap 'rm -f "$OUT"' EXIT
"$D" eval --scene fixtures/scenes/golden-beam.toml --calibrate-damping --damping-scale 1.5 \
  --json "$OUT" > /dev/null
python3 - "$OUT" fixtures/golden/eval-golden.json <<'PY'
import json, sys
e = json.load(open(sys.argv[1]))
for k in ("wall_seconds", "modal_seconds"):
    e.pop(k, None)
for m in e["methods"]:
    for k in ("ms_per_step", "speedup_vs_truth"):
        m.pop(k, None)
open(sys.argv[2], "w").write(json.dumps(e, indent=2, sort_keys=True) + "\n")
PY
echo "wrote fixtures/golden/eval-golden.json" >&2
