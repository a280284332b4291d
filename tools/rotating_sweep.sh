#!/usr/bin/env bash
# The rotating-load scene's forced-response sweep in docs/dynamics.md: copies of
# fixtures/scenes/beam-rotating-load.toml with the field's turning period P from 4.5 to 8 s,
# run for 60 s (r = 40, f32 weights), and per P the probe's mean half-swing over the second
# half of its swings for the truth, linear modal, warped linear and DeepWarp, each of the last
# two with no correction and with the whirl correction alone (`--no-corrections
# --whirl-correction 2 --uncorrected`), and the trajectory errors. Usage: bash tools/rotating_sweep.sh [P ...]   (from the repository root;
# about 20 s per period on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p deepwarp-cli
D=${CARGO_TARGET_DIR:-target}/release/deepwarp
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
PERIODS=("$@")
[ ${#PERIODS[@]} -eq 0 ] && PERIODS=(4.5 5.0 5.3 5.6 6.0 6.2 6.5 7.0 8.0)
for P in "${PERIODS[@]}"; do
  sed -e "s|\.\./meshes/|$PWD/fixtures/meshes/|; s|\.\./nets/|$PWD/fixtures/nets/|g" \
      -e "s|^modes = .*|modes = [40]\nquant = [\"f32\"]|; s|^period = .*|period = $P|; s|^steps = .*|steps = 1500|" \
      -e "/^net_i8/d" fixtures/scenes/beam-rotating-load.toml > "$W/p$P.toml"
  echo "== P = $P s" >&2
  "$D" eval --scene "$W/p$P.toml" --no-corrections --whirl-correction 2 --uncorrected --json "$W/p$P.json" > /dev/null
done
python3 - "$W" "${PERIODS[@]}" <<'PY'
import json, sys
w, periods = sys.argv[1], sys.argv[2:]
def swing(m):
    late = [a for a, _ in m["probe_swings"][len(m["probe_swings"]) // 2:]]
    return sum(late) / len(late) if late else float("nan")
print("| P (s) | truth | linear modal | warped linear | DeepWarp | warped linear, whirl-corrected | DeepWarp, whirl-corrected | error: linear modal / modal warping / DeepWarp / DeepWarp whirl-corrected |")
print("|---|---:|---:|---:|---:|---:|---:|---|")
for p in periods:
    e = json.load(open(f"{w}/p{p}.json"))
    ms = {(m["name"], m["modes"], m["quant"]): m for m in e["methods"]}
    t, lm, mw = ms[("truth", None, None)], ms[("linear_modal", 40, None)], ms[("modal_warping", 40, None)]
    wl, dw = ms[("warped_linear_uncorrected", 40, None)], ms[("deepwarp_uncorrected", 40, "f32")]
    wlc, dwc = ms[("warped_linear", 40, None)], ms[("deepwarp", 40, "f32")]
    errs = " / ".join(f"{m['relative_error']:.2f}" for m in (lm, mw, dw, dwc))
    print(f"| {p} | {swing(t):.2f} | {swing(lm):.2f} | {swing(wl):.2f} | {swing(dw):.2f} | {swing(wlc):.2f} | {swing(dwc):.2f} | {errs} |")
PY
