#!/usr/bin/env bash
# Regenerates the shipped scenes' reports (docs/scenes/NAME/) and the tables made from their
# eval.json: the per-scene tables of docs/results.md (also written whole to
# docs/scenes/README.md) and the one results table of README.md, each between its markers.
# Usage: bash tools/scenes.sh [SCENE.toml ...]   (from the repository root; default: every
# scene in fixtures/scenes), or bash tools/scenes.sh --tables-only, which evaluates nothing and
# rewrites the tables from the docs/scenes/*/eval.json there are. DEEPWARP=PATH runs that
# binary instead of building this checkout's.
set -euo pipefail
cd "$(dirname "$0")/.."
TABLES_ONLY=0
if [ "${1:-}" = --tables-only ]; then
  TABLES_ONLY=1
  shift
fi
if [ "$TABLES_ONLY" = 0 ]; then
  if [ -n "${DEEPWARP:-}" ]; then
    D=$DEEPWARP
  else
    cargo build --release -q
    D=target/release/deepwarp
  fi
  SCENES=("$@")
  # golden-*.toml are the golden tests' scenes (fixtures/golden/), not reported here.
  [ ${#SCENES[@]} -eq 0 ] && SCENES=(fixtures/scenes/cylinder-dt50.toml $(ls fixtures/scenes/*.toml | grep -v -e cylinder-dt50 -e /golden-))
  mkdir -p docs/scenes
  # Damping: one factor on the Rayleigh coefficients is fitted on the trajectory scene
  # cylinder-dt50 (--calibrate-damping) and then checked, unchanged, on every other scene
  # (--damping-scale), so the other scenes measure it on data it was not fitted to.
  SCALE=""
  for S in "${SCENES[@]}"; do
    N=$(basename "$S" .toml)
    echo "== $N" >&2
    mkdir -p "docs/scenes/$N"
    EXTRA=()
    if [ "$N" = cylinder-dt50 ]; then
      EXTRA=(--calibrate-damping)
    elif [ -n "$SCALE" ]; then
      EXTRA=(--damping-scale "$SCALE")
    fi
    # Every scene runs DeepWarp's default (the corrections its static measurement shows help)
    # beside the same runs with none (--uncorrected) and with each one left out (--ablations).
    EXTRA+=(--uncorrected --ablations)
    "$D" eval --scene "$S" --report "docs/scenes/$N" --json "docs/scenes/$N/eval.json" "${EXTRA[@]}" > /dev/null
    if [ "$N" = cylinder-dt50 ]; then
      SCALE=$(python3 -c "import json; m=[m for m in json.load(open('docs/scenes/$N/eval.json'))['methods'] if m['name']=='deepwarp_damping_matched']; print(m[0]['damping_scale'] if m else '')")
      echo "damping factor fitted on $N: ${SCALE:-none}" >&2
    fi
  done
fi
python3 - <<'PY'
import glob, json, os
rows, checks, scaled_rows, before_rows, before_checks, decisions = [], [], [], [], [], []
dt = lambda x: "–" if x is None else f"{x:.3f}"
for path in sorted(glob.glob("docs/scenes/*/eval.json")):
    e = json.load(open(path))
    name = e["name"]
    ms = {(m["name"], m["modes"], m["quant"]): m for m in e["methods"]}
    truth = ms[("truth", None, None)]
    rs = sorted({m["modes"] for m in e["methods"] if m["modes"] is not None})
    on = [d["name"] for d in e.get("corrections", []) if d["on"]]
    for d in e.get("corrections", []):
        res = "" if d["residual_fitted"] is None else f" (static residual {d['residual_fitted']:.3g} fitted against {d['residual_none']:.3g} with none)"
        decisions.append(f"- {name}: `{d['name']}` {'on' if d['on'] else 'off'}: {d['reason']}{res}.")
    for r in rs:
        get = lambda n, q=None: ms.get((n, r, q))
        dw, lm, mw, rsw = get("deepwarp", "f32"), get("linear_modal"), get("modal_warping"), get("rotation_strain")
        if not (dw and lm and mw and rsw):
            continue
        i8 = get("deepwarp", "i8")
        rows.append(f"| {name} | {r} | {truth['ms_per_step']:.1f} | {lm['relative_error']:.3f} | {mw['relative_error']:.3f} | {rsw['relative_error']:.3f} | {dw['relative_error']:.3f} | {i8['relative_error'] if i8 else float('nan'):.3f} | {dw['ms_per_step']:.3f} | {dw['speedup_vs_truth']:.0f}× |")
        best = min(mw["relative_error"], rsw["relative_error"])
        ok1 = dw["relative_error"] <= 0.5 * best
        ok2 = dw["relative_error"] <= 0.2 * lm["relative_error"]
        checks.append(f"- {name}, r = {r}: DeepWarp / best geometric warp = {dw['relative_error']/best:.2f} (target ≤ 0.5: {'met' if ok1 else 'missed'}); DeepWarp / linear modal = {dw['relative_error']/lm['relative_error']:.2f} (target ≤ 0.2: {'met' if ok2 else 'missed'}).")
        # Before (no correction) and after (the default), with each correction left out, in one run.
        un = get("deepwarp_uncorrected", "f32")
        if un:
            keys = ("deformation_damping", "period_correction", "whirl_correction")
            ablated = {k: get(f"deepwarp_no_{k}", "f32") for k in keys}
            runs = [("none", un)] + [(f"all but {k}", m) for k, m in ablated.items() if m] + [("default", dw)]
            best_run = min(runs, key=lambda x: x[1]["relative_error"])
            cells = " | ".join(f"{m['relative_error']:.4f}" if m else "–" for m in ablated.values())
            before_rows.append(f"| {name} | {r} | {', '.join(on) or '–'} | {un['relative_error']:.4f} | {cells} | {dw['relative_error']:.4f} | {best_run[0]} | {dw['relative_error'] / best_run[1]['relative_error']:.3f} | {dt(truth['probe_period_s'])} | {dt(un['probe_period_s'])} → {dt(dw['probe_period_s'])} | {un['ms_per_step']:.3f} → {dw['ms_per_step']:.3f} |")
            ok = dw["relative_error"] <= best_run[1]["relative_error"]
            before_checks.append(f"- {name}, r = {r}: the default's error {dw['relative_error']:.4f} against the best of these runs ({best_run[0]}, {best_run[1]['relative_error']:.4f}): {'as accurate or more' if ok else 'less accurate (missed)'}; against no correction {un['relative_error']:.4f}.")
    for m in e["methods"]:
        if m["name"] == "deepwarp_damping_matched":
            base = ms.get(("deepwarp", m["modes"], "f32"))
            checks.append(f"- {name}, r = {m['modes']}: damping × {m['damping_scale']:.3f} fitted here (DeepWarp's probe decay matched to the truth's): DeepWarp error {base['relative_error']:.3f} → {m['relative_error']:.3f}; probe log decrement {dt(base['probe_log_decrement'])} → {dt(m['probe_log_decrement'])}, truth {dt(truth['probe_log_decrement'])}.")
        if m["name"] == "deepwarp_damping_scaled":
            r = m["modes"]
            base = ms.get(("deepwarp", r, "f32"))
            lm = ms.get(("linear_modal_damping_scaled", r, None))
            mw = ms.get(("modal_warping_damping_scaled", r, None))
            rsw = ms.get(("rotation_strain_damping_scaled", r, None))
            best = min(mw["relative_error"], rsw["relative_error"])
            ok1 = m["relative_error"] <= 0.5 * best
            ok2 = m["relative_error"] <= 0.2 * lm["relative_error"]
            scaled_rows.append(f"| {name} | {r} | {m['damping_scale']:.3f} | {lm['relative_error']:.3f} | {mw['relative_error']:.3f} | {rsw['relative_error']:.3f} | {base['relative_error']:.3f} → {m['relative_error']:.3f} | {dt(truth['probe_log_decrement'])} | {dt(base['probe_log_decrement'])} → {dt(m['probe_log_decrement'])} |")
            checks.append(f"- {name}, r = {r}, with the damping factor fitted on cylinder-dt50 applied to every modal method: DeepWarp / best geometric warp = {m['relative_error']/best:.2f} ({'met' if ok1 else 'missed'}); DeepWarp / linear modal = {m['relative_error']/lm['relative_error']:.2f} ({'met' if ok2 else 'missed'}).")
    if "dragon" in name:
        for m in [m for m in e["methods"] if m["name"] == "deepwarp" and m["quant"] == "f32"]:
            checks.append(f"- {name}, r = {m['modes']}: DeepWarp is {m['speedup_vs_truth']:.0f}× faster per step than the truth (target ≥ 1000×: {'met' if m['speedup_vs_truth'] >= 1000 else 'missed'}).")
table = [
    "DeepWarp is the default configuration (`deepwarp`: stiffness warping, the network, and the dynamics corrections each scene's static measurement shows help; the decisions are listed below); linear modal and the geometric warps are the scene-damped baselines.", "",
    "| scene | r | truth ms/step | linear modal | modal warping | rotation-strain | DeepWarp f32 | DeepWarp i8 | DeepWarp ms/step | speed-up vs truth |",
    "|---|---|---|---|---|---|---|---|---|---|",
] + rows
table += ["", "The dynamics corrections before and after, in one run (`eval --uncorrected --ablations`): DeepWarp f32 with no correction, with every correction the default has but one, and the default. The corrections are decided on the truth's static equilibria (`docs/dynamics.md`), never on the trajectory scored here.", "",
          "| scene | r | corrections on | no correction | without the deformation damping | without the period correction | without the whirl correction | default | best run | default / best | truth probe period (s) | DeepWarp probe period (s), none → default | DeepWarp ms/step, none → default |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"] + before_rows
table += ["", "What each scene's measurement decided:", ""] + decisions
scaled = [
    "| scene | r | damping factor | linear modal | modal warping | rotation-strain | DeepWarp f32 (scene damping → scaled) | truth log decrement | DeepWarp log decrement |",
    "|---|---|---|---|---|---|---|---|---|",
] + scaled_rows
table += ["", "The same scenes with one factor on the Rayleigh coefficients of every modal method, fitted on `cylinder-dt50` so that DeepWarp's probe decay matches the truth's (`--calibrate-damping`) and applied unchanged here (`--damping-scale`).", ""] + scaled
checks += ["", "The default against the runs without one or all of its corrections:", ""] + before_checks
text = "\n".join(table) + "\n\nRelative trajectory error against the full nonlinear Newmark truth (all steps, all output nodes); times are medians per step in the same run. Per-scene reports, plots and every method: `docs/scenes/NAME/report.md`. Regenerate with `bash tools/scenes.sh`.\n\nTargets:\n\n" + "\n".join(checks) + "\n"
open("docs/scenes/README.md", "w").write("# Shipped scenes: error against run time\n\n" + text)


def splice(path, body, begin="<!-- scenes:begin -->", end="<!-- scenes:end -->"):
    """Writes `body` between the markers `begin` and `end` of `path`, which it must have."""
    doc = open(path).read()
    if begin not in doc or end not in doc:
        raise SystemExit(f"{path} lacks the markers {begin} and {end}")
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    open(path, "w").write(head + begin + "\n" + body + end + tail)


splice("docs/results.md", text)

# README.md's one table: per shipped scene (fixtures/scenes/NAME.toml, the golden tests' aside)
# at its largest r, the default DeepWarp (f32 weights) against the scene-damped linear modal
# and the better of the two geometric warps at the same r.
summary = [
    "| scene | r | linear modal | best geometric warp | DeepWarp | truth ms/step | DeepWarp ms/step | speed-up vs truth |",
    "|---|---|---|---|---|---|---|---|",
]
for path in sorted(glob.glob("docs/scenes/*/eval.json")):
    name = os.path.basename(os.path.dirname(path))
    if name.startswith("golden-") or not os.path.exists(f"fixtures/scenes/{name}.toml"):
        continue
    e = json.load(open(path))
    ms = {(m["name"], m["modes"], m["quant"]): m for m in e["methods"]}
    truth = ms[("truth", None, None)]
    r = max(m["modes"] for m in e["methods"] if m["modes"] is not None)
    lm = ms[("linear_modal", r, None)]
    warps = [(ms[(n, r, None)], label) for n, label in (("modal_warping", "modal warping"), ("rotation_strain", "rotation-strain"))]
    best, label = min(warps, key=lambda w: w[0]["relative_error"])
    dw = ms[("deepwarp", r, "f32")]
    summary.append(f"| {name} | {r} | {lm['relative_error']:.3f} | {best['relative_error']:.3f} ({label}) | {dw['relative_error']:.3f} | {truth['ms_per_step']:.1f} | {dw['ms_per_step']:.3f} | {dw['speedup_vs_truth']:.0f}× |")
summary += ["", "DeepWarp is the default configuration with f32 weights: what `deepwarp build --scene fixtures/scenes/NAME.toml` ships (stiffness warping, the network, and the dynamics corrections the scene's static measurement shows help)."]
splice("README.md", "\n".join(summary) + "\n", "<!-- results:begin -->", "<!-- results:end -->")
print(text)
PY
