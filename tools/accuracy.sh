#!/usr/bin/env bash
# Regenerates docs/accuracy.md: `deepwarp compare` with the shipped networks
# (fixtures/nets/MATERIAL.dwn, trained on the training beam) on load directions not drawn in
# training, on the training beam and on the paper's Fig. 5 shape variations
# (tools/fig5_meshes.sh), for every nonlinear material.
# Usage: bash tools/accuracy.sh   (from the repository root; builds the release binary unless
#        DEEPWARP names one)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${DEEPWARP:-}" ]; then
  cargo build --release -q -p deepwarp-cli
fi
D=${DEEPWARP:-target/release/deepwarp}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
export DEEPWARP=$D
export INVERTED=$W/inverted.txt
: > "$INVERTED"
bash tools/fig5_meshes.sh "$W/fig5" > "$W/shapes.tsv"
MODES=40
COMMON=(--young 1e5 --poisson 0.3 --density 1000)
# Held-out directions (magnitude 0.5 m/s², max truth displacement ≈ 4 m on the 6 m beam).
BEAM_LOADS=("gravity:0,-0.5,0" "gravity:0.3,-0.5,0.2" "gravity:0,-0.35,0.35" "gravity:0.25,-0.1,-0.45" "gravity:0,-0.05,0")
SHAPE_LOAD="gravity:0.3,-0.5,0.2"
row() { # MAT SHAPE LOAD JSON
  python3 - "$@" <<'PY'
import json, os, sys
mat, shape, load, path = sys.argv[1:]
c = json.load(open(path)); e = c["relative_error"]
f = lambda k: f"{e[k]:.3f}" if k in e else "–"
# The runtime columns to five decimals: the i8 check compares them at errors down to 0.001,
# where four would round a 10 % step by up to 7 %.
f5 = lambda k: f"{e[k]:.5f}" if k in e else "–"
dw, lin = e["deepwarp"], e["linear"]
best = min(e["modal_warping"], e["rotation_strain"])
warp_ok = dw <= 0.5 * best or (best < 0.02 and dw <= 0.01)
target = "met" if warp_ok and dw <= lin / 3 else "**missed**"
if not all(c["warping_converged"].values()):
    target += " (warping not converged)"
# A truth with inverted elements (det F <= 0) is listed below the tables.
inv = c["truth_stretches"]["inverted"]
if inv:
    with open(os.environ["INVERTED"], "a") as out:
        print(f"{mat} / {shape} `{load}`: {inv} elements, smallest det F {c['truth_stretches']['min_det_f']:.2f}", file=out)
print(f"| {mat} | {shape} | `{load}` | {c['max_displacement_truth']:.2f} | {f('linear')} | {f('modal_warping')} | {f('rotation_strain')} | {f('warped_linear')} | {f('deepwarp')} | {f5('deepwarp_runtime')} | {f5('deepwarp_i8')} | {dw/lin:.3f} | {dw/best:.2f} | {target} |")
PY
}
HEADER="| material | shape | load | max truth (m) | linear | modal warping | rotation-strain | warped linear | DeepWarp (host) | DeepWarp runtime f32, r = $MODES | runtime i8 | DeepWarp / linear | DeepWarp / best warp | target |
|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for MAT in corotational stvk neo-hookean; do
  NET=fixtures/nets/$MAT.dwn
  NET_I8=fixtures/nets/$MAT.i8.dwn
  for L in "${BEAM_LOADS[@]}"; do
    "$D" compare --mesh fixtures/meshes/beam.msh "${COMMON[@]}" --material "$MAT" --fix "x<=0.001" \
      --load "$L" --net "$NET" --net-i8 "$NET_I8" --modes $MODES --json "$W/c.json" >/dev/null
    row "$MAT" "training beam" "$L" "$W/c.json" >> "$W/beam.md"
  done
  while IFS=$'\t' read -r NAME MESH FIX _ _; do
    [ "$NAME" = name ] && continue
    eval "FIXES=($FIX)"
    "$D" compare --mesh "$MESH" "${COMMON[@]}" --material "$MAT" "${FIXES[@]}" \
      --load "$SHAPE_LOAD" --net "$NET" --net-i8 "$NET_I8" --modes $MODES --json "$W/c.json" >/dev/null
    row "$MAT" "$NAME" "$SHAPE_LOAD" "$W/c.json" >> "$W/shapes.md"
  done < "$W/shapes.tsv"
done

# The wider held-out set. Load sizes are fractions of the training range: the training ramps
# stop at max |ũ| = 2 R (`train-data --max-displacement 2`, R the unit sphere's radius), so a
# fraction f of the range is the load whose LINEAR max displacement is 2 f R, with R taken as
# half the mesh's bounding-box diagonal (the network's sphere is centred at the vertex centroid;
# on these shapes the two agree to a few %). One linear solve per shape and direction gives the
# scale.
FRACTIONS=(0.02 0.1 0.3 0.5)
DIR="0.3,-0.5,0.2"
scaled() { # KIND(gravity|nodes:REGION) DIR FRACTION MESH FIX... : the load string
  local kind=$1 dir=$2 frac=$3 mesh=$4
  shift 4
  "$D" solve --mesh "$mesh" "${COMMON[@]}" --material linear "$@" --load "$kind:$dir" \
    --json "$W/lin.json" >/dev/null
  "$D" mesh info "$mesh" --json "$W/info.json" >/dev/null
  python3 - "$kind" "$dir" "$frac" "$W/lin.json" "$W/info.json" <<'PY'
import json, math, sys
kind, d, frac, lin, info = sys.argv[1:]
d = [float(x) for x in d.split(",")]
n = math.sqrt(sum(x * x for x in d))
u1 = json.load(open(lin))["max_displacement"] / n      # per unit load magnitude
lo, hi = json.load(open(info))["bbox"]
radius = 0.5 * math.sqrt(sum((b - a) ** 2 for a, b in zip(lo, hi)))
g = float(frac) * 2 * radius / u1
print(f"{kind}:" + ",".join(f"{g * x / n:.6g}" for x in d))
PY
}
for MAT in corotational stvk neo-hookean; do
  NET=fixtures/nets/$MAT.dwn
  NET_I8=fixtures/nets/$MAT.i8.dwn
  {
    printf 'training beam\tfixtures/meshes/beam.msh\t--fix "x<=0.001"\n'
    tail -n +2 "$W/shapes.tsv" | cut -f1-3
  } | while IFS=$'\t' read -r NAME MESH FIX; do
    eval "FIXES=($FIX)"
    for F in "${FRACTIONS[@]}"; do
      L=$(scaled gravity "$DIR" "$F" "$MESH" "${FIXES[@]}")
      "$D" compare --mesh "$MESH" "${COMMON[@]}" --material "$MAT" "${FIXES[@]}" \
        --load "$L" --net "$NET" --net-i8 "$NET_I8" --modes $MODES --json "$W/c.json" >/dev/null
      row "$MAT" "$NAME, $F of range" "$L" "$W/c.json" >> "$W/sizes.md"
    done
  done
  for PD in "0,-1,0" "$DIR"; do
    for F in 0.1 0.3; do
      L=$(scaled "nodes:x>=5.999" "$PD" "$F" fixtures/meshes/beam.msh --fix "x<=0.001")
      "$D" compare --mesh fixtures/meshes/beam.msh "${COMMON[@]}" --material "$MAT" \
        --fix "x<=0.001" --load "$L" --net "$NET" --net-i8 "$NET_I8" --modes $MODES --json "$W/c.json" >/dev/null
      row "$MAT" "training beam, tip, $F of range" "$L" "$W/c.json" >> "$W/tip.md"
    done
  done
  for NU in 0.25 0.35; do
    for F in 0.1 0.3; do
      L=$(scaled gravity "$DIR" "$F" fixtures/meshes/beam.msh --fix "x<=0.001")
      "$D" compare --mesh fixtures/meshes/beam.msh --young 1e5 --poisson $NU --density 1000 \
        --material "$MAT" --fix "x<=0.001" --load "$L" --net "$NET" --net-i8 "$NET_I8" --modes $MODES \
        --json "$W/c.json" >/dev/null
      row "$MAT" "training beam, ν = $NU, $F of range" "$L" "$W/c.json" >> "$W/nu.md"
    done
  done
done
{
  echo "# Accuracy"
  echo
  echo "Generated by \`bash tools/accuracy.sh\` on $(date -u +%Y-%m-%d), with the shipped networks"
  echo "\`fixtures/nets/MATERIAL.dwn\` (trained on the training beam, ν ∈ {0.2, 0.3, 0.4, 0.45}; see"
  echo "\`fixtures/README.md\`). Each row is one \`deepwarp compare\` at k = 1e5, ν = 0.3, ρ = 1000:"
  echo "relative nodal L2 error against the nonlinear static truth (load-stepped Newton), all nodes."
  echo "\`modal warping\` and \`rotation-strain\` are the paper's eq. 4 and eq. 5 on the full linear ũ;"
  echo "\`warped linear\` is stiffness warping at its static equilibrium without the network (the"
  echo "equilibrium DeepWarp (host) corrects: a fixed point from the linear answer, or where that does"
  echo "not converge the load applied again from rest in 16 steps, the branch a body follows as it is"
  echo "loaded; a row whose fixed point still does not converge says so);"
  echo "\`DeepWarp (host)\` adds the f32 network in f64 on the host; the runtime columns are the no_std"
  echo "runtime itself (r = $MODES modes, warping, the embedded net, f32 or i8 weights) stepped to"
  echo "static equilibrium; the i8 weights are the shipped \`fixtures/nets/MATERIAL.i8.dwn\` (levels fitted to the data; \`fixtures/README.md\`)."
  echo "The last column is DeepWarp (host) over linear."
  echo
  echo "## Held-out load directions on the training beam"
  echo
  echo "$HEADER"
  cat "$W/beam.md"
  echo
  echo "## The paper's Fig. 5 shapes (network trained on the beam only)"
  echo
  echo "Shapes from \`bash tools/fig5_meshes.sh DIR\` (see \`fixtures/meshes/README.md\`), load \`$SHAPE_LOAD\`;"
  echo "the runtime columns as above."
  echo
  echo "$HEADER"
  cat "$W/shapes.md"
  echo
  echo "## Load sizes: 0.02, 0.1, 0.3 and 0.5 of the training range"
  echo
  echo "Every shape, direction \`$DIR\`, scaled so that the linear max displacement is the fraction f of"
  echo "the training ramps' 2 R (R: half the bounding-box diagonal; see the script)."
  echo
  echo "$HEADER"
  cat "$W/sizes.md"
  echo
  echo "## Point loads at the tip (\`nodes:x>=5.999\`: a total force shared by the tip face's nodes)"
  echo
  echo "$HEADER"
  cat "$W/tip.md"
  echo
  echo "## Poisson ratios between the training ones (trained on 0.2, 0.3, 0.4, 0.45)"
  echo
  echo "$HEADER"
  cat "$W/nu.md"
  echo
  python3 - "$W/beam.md" "$W/shapes.md" "$W/sizes.md" "$W/tip.md" "$W/nu.md" <<'PY'
import os, sys
def rows(p):
    return [[c.strip() for c in l.split("|")[1:-1]] for l in open(p) if l.startswith("| ")]
beam, shapes = rows(sys.argv[1]), rows(sys.argv[2])
every = [r for p in sys.argv[1:] for r in rows(p)]
missed = [r for r in every if r[13] != "met"]
print(f"Targets on every row: DeepWarp at most ½ of the best geometric warp (modal warping or")
print(f"rotation-strain), or at most 0.01 where that warp is already below 0.02, and at most ⅓ of")
print(f"linear: met on {len(every) - len(missed)} of {len(every)} rows.")
print()
def group(key):
    total, miss = {}, {}
    for r in every:
        k = key(r)
        total[k] = total.get(k, 0) + 1
        miss[k] = miss.get(k, 0) + (r[13] != "met")
    return ", ".join(f"{k} {miss[k]}/{total[k]}" for k in total)
size = lambda r: next((f for f in ("0.02", "0.1", "0.3", "0.5") if f"{f} of range" in r[1]), "paper-scale")
print(f"- Misses by load size: {group(size)}.")
print(f"- Misses by shape: {group(lambda r: r[1].split(',')[0])}.")
print(f"- Misses by material: {group(lambda r: r[0])}.")
print("- What dominates each miss: `docs/training.md`, \"The misses that are left\".")
print()
def misses(rs, target):
    return [f"{r[0]} / {r[1]} {r[2]} ({float(r[11]):.3f})" for r in rs if not float(r[11]) <= target]
i8 = [f"{r[0]} / {r[1]} {r[2]}" for r in every if r[9] != "–" and not float(r[10]) <= 1.1 * float(r[9])]
print("Targets: DeepWarp at most 1/5 of linear's error on the training beam, at most 1/3")
print("on each Fig. 5 shape; i8 adds at most 10 % to the f32 runtime's error.")
print()
m = misses(beam, 0.2)
print(f"- Training beam, misses of 1/5: {'; '.join(m) if m else 'none'}.")
m = misses(shapes, 1 / 3)
print(f"- Fig. 5 shapes, misses of 1/3: {'; '.join(m) if m else 'none'}.")
checked = sum(r[9] != "–" for r in every)
print(f"- Rows where i8 adds more than 10 % (of {checked} with runtime columns): {'; '.join(i8) if i8 else 'none'}.")
inverted = [l.strip() for l in open(os.environ["INVERTED"]) if l.strip()]
print()
print("Rows whose truth has inverted elements (det F ≤ 0; `compare` JSON `truth_stretches`), where")
print("the law's equilibrium has collapsed elements (StVK's softening under compression):")
print(f"{'; '.join(inverted) if inverted else 'none'}.")
PY
} > docs/accuracy.md
echo "wrote docs/accuracy.md"
