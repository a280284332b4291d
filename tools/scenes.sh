#!/usr/bin/env bash
# Regenerates the shipped scenes' reports (docs/scenes/NAME/) and the tables made from their
# eval.json: the per-scene tables of docs/results.md (also written whole to
# docs/scenes/README.md) and the one results table of README.md, each between its markers.
# Usage: bash tools/scenes.sh [SCENE.toml ...]   (from the repository root; default: every
# scene in fixtures/scenes), or bash tools/scenes.sh --tables-only, which evaluates nothing and
# rewrites the tables from the docs/scenes/*/eval.json there are.
set -euo pipefail
cd "$(dirname "$0")/.."
TABLES_ONLY=0
if [ "${1:-}" = --tables-only ]; then
  TABLES_ONLY=1
  shift
fi
if [ "$TABLES_ONLY" = 0 ]; then
  cargo build --release -q
  D=target/release/deepwarp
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
    # The runtime's deformation damping (the scene's own Rayleigh coefficients; no fitting),
    # period correction and whirl correction: measured on static equilibria along the 6, 2 and
    # 2 lowest modes, which on the dragon (15k nodes) would take longer than its whole
    # evaluation, so they are left out there.
    case "$N" in
      dragon-*) ;;
      *) EXTRA+=(--deformation-damping 6 --period-correction 2 --whirl-correction 2) ;;
    esac
    "$D" eval --scene "$S" --report "docs/scenes/$N" --json "docs/scenes/$N/eval.json" "${EXTRA[@]}" > /dev/null
    if [ "$N" = cylinder-dt50 ]; then
      SCALE=$(python3 -c "import json; m=[m for m in json.load(open('docs/scenes/$N/eval.json'))['methods'] if m['name']=='deepwarp_damping_matched']; print(m[0]['damping_scale'] if m else '')")
      echo "damping factor fitted on $N: ${SCALE:-none}" >&2
    fi
  done
fi
python3 - <<'PY'
import glob, json, os
rows, checks, scaled_rows, deformed_rows, deformed_checks = [], [], [], [], []
period_rows, period_checks = [], []
whirl_rows, whirl_checks = [], []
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
    dt = lambda x: "–" if x is None else f"{x:.3f}"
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
    for m in e["methods"]:
        if m["name"] != "deepwarp_deformation_damping":
            continue
        r = m["modes"]
        base = ms.get(("deepwarp", r, "f32"))
        plain = [ms.get((n, r, None)) for n in ("linear_modal", "modal_warping", "rotation_strain")]
        same = [ms.get((n + "_deformation_damping", r, None)) for n in ("linear_modal", "modal_warping", "rotation_strain")]
        if not all(plain + same):
            continue
        e0 = m["relative_error"]
        best_plain = min(plain[1]["relative_error"], plain[2]["relative_error"])
        best_same = min(same[1]["relative_error"], same[2]["relative_error"])
        deformed_rows.append(f"| {name} | {r} | {base['relative_error']:.3f} → {e0:.3f} | {plain[0]['relative_error']:.3f} / {same[0]['relative_error']:.3f} | {plain[1]['relative_error']:.3f} / {same[1]['relative_error']:.3f} | {plain[2]['relative_error']:.3f} / {same[2]['relative_error']:.3f} | {dt(truth['probe_log_decrement'])} | {dt(base['probe_log_decrement'])} → {dt(m['probe_log_decrement'])} | {base['ms_per_step']:.3f} → {m['ms_per_step']:.3f} |")
        v = lambda x, t: f"{x:.2f} ({'met' if x <= t else 'missed'})"
        deformed_checks.append(f"- {name}, r = {r}: against the scene-damped methods, DeepWarp / best geometric warp = {v(e0 / best_plain, 0.7)}, DeepWarp / linear modal = {v(e0 / plain[0]['relative_error'], 0.35)}; against the same methods with the deformation damping too, {v(e0 / best_same, 0.7)} and {v(e0 / same[0]['relative_error'], 0.35)}.")
    for m in e["methods"]:
        if m["name"] != "deepwarp_deformation_damping_period_corrected":
            continue
        r = m["modes"]
        dd = ms.get(("deepwarp_deformation_damping", r, "f32"))
        plain = [ms.get((n, r, None)) for n in ("linear_modal", "modal_warping", "rotation_strain")]
        if not (dd and all(plain)):
            continue
        e0 = m["relative_error"]
        best_plain = min(plain[1]["relative_error"], plain[2]["relative_error"])
        period_rows.append(f"| {name} | {r} | {dd['relative_error']:.3f} → {e0:.3f} | {plain[0]['relative_error']:.3f} | {best_plain:.3f} | {dt(truth['probe_period_s'])} | {dt(dd['probe_period_s'])} → {dt(m['probe_period_s'])} | {dt(truth['probe_log_decrement'])} | {dt(dd['probe_log_decrement'])} → {dt(m['probe_log_decrement'])} | {dd['ms_per_step']:.3f} → {m['ms_per_step']:.3f} |")
        v = lambda x, t: f"{x:.2f} ({'met' if x <= t else 'missed'})"
        period_checks.append(f"- {name}, r = {r}: against the scene-damped methods, DeepWarp / best geometric warp = {v(e0 / best_plain, 0.7)}, DeepWarp / linear modal = {v(e0 / plain[0]['relative_error'], 0.35)}.")
    for m in e["methods"]:
        if m["name"] != "deepwarp_deformation_damping_period_corrected_whirl_corrected":
            continue
        r = m["modes"]
        pc = ms.get(("deepwarp_deformation_damping_period_corrected", r, "f32"))
        plain = [ms.get((n, r, None)) for n in ("linear_modal", "modal_warping", "rotation_strain")]
        if not (pc and all(plain)):
            continue
        e0 = m["relative_error"]
        best_plain = min(plain[1]["relative_error"], plain[2]["relative_error"])
        whirl_rows.append(f"| {name} | {r} | {pc['relative_error']:.3f} → {e0:.3f} | {plain[0]['relative_error']:.3f} | {best_plain:.3f} | {dt(truth['probe_period_s'])} | {dt(pc['probe_period_s'])} → {dt(m['probe_period_s'])} | {pc['ms_per_step']:.3f} → {m['ms_per_step']:.3f} |")
        v = lambda x, t: f"{x:.2f} ({'met' if x <= t else 'missed'})"
        whirl_checks.append(f"- {name}, r = {r}: against the scene-damped methods, DeepWarp / best geometric warp = {v(e0 / best_plain, 0.7)}, DeepWarp / linear modal = {v(e0 / plain[0]['relative_error'], 0.35)}.")
    if "dragon" in name:
        dw = [m for m in e["methods"] if m["name"] == "deepwarp" and m["quant"] == "f32"]
        for m in dw:
            checks.append(f"- {name}, r = {m['modes']}: DeepWarp is {m['speedup_vs_truth']:.0f}× faster per step than the truth (target ≥ 1000×: {'met' if m['speedup_vs_truth'] >= 1000 else 'missed'}).")
table = [
    "| scene | r | truth ms/step | linear modal | modal warping | rotation-strain | DeepWarp f32 | DeepWarp i8 | DeepWarp ms/step | speed-up vs truth |",
    "|---|---|---|---|---|---|---|---|---|---|",
] + rows
scaled = [
    "| scene | r | damping factor | linear modal | modal warping | rotation-strain | DeepWarp f32 (scene damping → scaled) | truth log decrement | DeepWarp log decrement |",
    "|---|---|---|---|---|---|---|---|---|",
] + scaled_rows
table += ["", "The same scenes with one factor on the Rayleigh coefficients of every modal method, fitted on `cylinder-dt50` so that DeepWarp's probe decay matches the truth's (`--calibrate-damping`) and applied unchanged here (`--damping-scale`): linear damping on the modes dissipates less than the nonlinear reference does.", ""] + scaled
if deformed_rows:
    table += ["", "The runtime's deformation damping (`build`/`eval --deformation-damping`, `docs/dynamics.md`): the scene's own Rayleigh coefficients, plus the stiffness-proportional damping the nonlinear body's deformed poses show, measured on the truth's static equilibria (no trajectory fitting). Each baseline column gives the scene-damped run / the same method with the deformation damping.", "",
              "| scene | r | DeepWarp f32 (scene damping → deformation damping) | linear modal | modal warping | rotation-strain | truth log decrement | DeepWarp log decrement | DeepWarp ms/step |",
              "|---|---|---|---|---|---|---|---|---|"] + deformed_rows
    checks += ["", "Targets with the deformation damping (trajectory: DeepWarp ≤ 0.7 × the best geometric warp and ≤ 0.35 × linear modal at the same r):", ""] + deformed_checks
if period_rows:
    table += ["", "The runtime's period correction on top (`build`/`eval --period-correction`, `docs/dynamics.md`): a modal mass per mode that gives stiffness warping the period the nonlinear body has about a loaded equilibrium, measured on both's static equilibria along the 2 lowest modes (no trajectory fitting). DeepWarp runs with the deformation damping → with the deformation damping and the period correction; the baselines are scene-damped.", "",
              "| scene | r | DeepWarp f32 (deformation damping → + period correction) | linear modal | best geometric warp | truth probe period (s) | DeepWarp probe period (s) | truth log decrement | DeepWarp log decrement | DeepWarp ms/step |",
              "|---|---|---|---|---|---|---|---|---|---|"] + period_rows
    checks += ["", "Targets with the deformation damping and the period correction (trajectory: DeepWarp ≤ 0.7 × the best geometric warp and ≤ 0.35 × linear modal at the same r):", ""] + period_checks
if whirl_rows:
    table += ["", "The runtime's whirl correction on top (`build`/`eval --whirl-correction`, `docs/dynamics.md`): where a deflection turns about the body's axis, the modal centrifugal load keeps only the share that is left once it is rotated back to the rest frame, as warping rotates every other load, measured at warping's static equilibria along the 2 lowest modes (no trajectory fitting). A swing in one plane is unchanged. DeepWarp runs with the deformation damping and the period correction → with the whirl correction too; the baselines are scene-damped.", "",
              "| scene | r | DeepWarp f32 (deformation damping + period correction → + whirl correction) | linear modal | best geometric warp | truth probe period (s) | DeepWarp probe period (s) | DeepWarp ms/step |",
              "|---|---|---|---|---|---|---|---|"] + whirl_rows
    checks += ["", "Targets with all three dynamics corrections (trajectory: DeepWarp ≤ 0.7 × the best geometric warp and ≤ 0.35 × linear modal at the same r):", ""] + whirl_checks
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
# at its largest r, DeepWarp f32 with the most dynamics corrections its report has (the
# shipped asset's configuration) against the scene-damped linear modal and the better of the
# two geometric warps at the same r.
FULL = "deepwarp_deformation_damping_period_corrected_whirl_corrected"
summary = [
    "| scene | r | linear modal | best geometric warp | DeepWarp | DeepWarp method (f32) | truth ms/step | DeepWarp ms/step | speed-up vs truth |",
    "|---|---|---|---|---|---|---|---|---|",
]
configs = {}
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
    dw = ms.get((FULL, r, "f32")) or ms[("deepwarp", r, "f32")]
    configs.setdefault(dw["name"], []).append(name)
    summary.append(f"| {name} | {r} | {lm['relative_error']:.3f} | {best['relative_error']:.3f} ({label}) | {dw['relative_error']:.3f} | `{dw['name']}` | {truth['ms_per_step']:.1f} | {dw['ms_per_step']:.3f} | {dw['speedup_vs_truth']:.0f}× |")
which = "; ".join(f"`{method}` on {', '.join(scenes)}" for method, scenes in configs.items())
summary += ["", f"DeepWarp is, with f32 weights, the reports' {which}."]
splice("README.md", "\n".join(summary) + "\n", "<!-- results:begin -->", "<!-- results:end -->")
print(text)
PY
