#!/usr/bin/env bash
# Regenerates the shipped scenes' reports (docs/scenes/NAME/) and the error-against-run-time
# summary (docs/scenes/README.md, also copied between the markers in README.md).
# Usage: bash tools/scenes.sh [SCENE.toml ...]   (from the repository root; default: every
# scene in fixtures/scenes). The dragon scene reads ../shared/meshes/paper/ and is skipped,
# with a note, when that folder is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
D=target/release/deepwarp
SCENES=("$@")
[ ${#SCENES[@]} -eq 0 ] && SCENES=(fixtures/scenes/*.toml)
mkdir -p docs/scenes
for S in "${SCENES[@]}"; do
  N=$(basename "$S" .toml)
  if grep -q "shared/meshes" "$S" && [ ! -d ../shared/meshes/paper ]; then
    echo "skipping $N: ../shared/meshes/paper is not here" >&2
    continue
  fi
  echo "== $N" >&2
  mkdir -p "docs/scenes/$N"
  EXTRA=()
  case "$N" in cylinder-*) EXTRA=(--calibrate-damping) ;; esac
  "$D" eval --scene "$S" --report "docs/scenes/$N" --json "docs/scenes/$N/eval.json" "${EXTRA[@]}" > /dev/null
done
python3 - <<'PY'
import glob, json, os
rows, checks = [], []
for path in sorted(glob.glob("docs/scenes/*/eval.json")):
    e = json.load(open(path))
    name = e["name"]
    ms = {(m["name"], m["modes"], m["quant"]): m for m in e["methods"]}
    truth = ms[("truth", None, None)]
    rs = sorted({m["modes"] for m in e["methods"] if m["modes"] is not None})
    for r in rs:
        get = lambda n, q=None: ms.get((n, r, q))
        dw, lm, mw, rsw = get("deepwarp", "f32"), get("linear_modal"), get("modal_warping"), get("rotation_strain")
        if not (dw and lm and mw and rsw):
            continue
        rows.append(f"| {name} | {r} | {truth['ms_per_step']:.1f} | {lm['relative_error']:.3f} | {mw['relative_error']:.3f} | {rsw['relative_error']:.3f} | {dw['relative_error']:.3f} | {get('deepwarp','i8')['relative_error'] if get('deepwarp','i8') else float('nan'):.3f} | {dw['ms_per_step']:.3f} | {dw['speedup_vs_truth']:.0f}× |")
        best = min(mw["relative_error"], rsw["relative_error"])
        ok1 = dw["relative_error"] <= 0.5 * best
        ok2 = dw["relative_error"] <= 0.2 * lm["relative_error"]
        checks.append(f"- {name}, r = {r}: DeepWarp / best geometric warp = {dw['relative_error']/best:.2f} (target ≤ 0.5: {'met' if ok1 else 'missed'}); DeepWarp / linear modal = {dw['relative_error']/lm['relative_error']:.2f} (target ≤ 0.2: {'met' if ok2 else 'missed'}).")
    if "dragon" in name:
        dw = [m for m in e["methods"] if m["name"] == "deepwarp" and m["quant"] == "f32"]
        for m in dw:
            checks.append(f"- {name}, r = {m['modes']}: DeepWarp is {m['speedup_vs_truth']:.0f}× faster per step than the truth (target ≥ 1000×: {'met' if m['speedup_vs_truth'] >= 1000 else 'missed'}).")
table = [
    "| scene | r | truth ms/step | linear modal | modal warping | rotation-strain | DeepWarp f32 | DeepWarp i8 | DeepWarp ms/step | speed-up vs truth |",
    "|---|---|---|---|---|---|---|---|---|---|",
] + rows
text = "\n".join(table) + "\n\nRelative trajectory error against the full nonlinear Newmark truth (all steps, all output nodes); times are medians per step in the same run. Per-scene reports, plots and every method: `docs/scenes/NAME/report.md`. Regenerate with `bash tools/scenes.sh`.\n\nTargets (issue 5):\n\n" + "\n".join(checks) + "\n"
open("docs/scenes/README.md", "w").write("# Shipped scenes: error against run time\n\n" + text)
readme = open("README.md").read()
a, b = "<!-- scenes:begin -->", "<!-- scenes:end -->"
if a in readme and b in readme:
    head, rest = readme.split(a, 1)
    _, tail = rest.split(b, 1)
    open("README.md", "w").write(head + a + "\n" + text + b + tail)
print(text)
PY
