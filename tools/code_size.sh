#!/usr/bin/env bash
# The runtime's machine-code size per feature set: the no_std check crate
# (runtime/nostd-check) built with `--profile nostd` for each set, its static library linked
# into a shared object that keeps only the code its entry points reach, and that object's
# `.text` measured.
#
# Usage: bash tools/code_size.sh [TARGET_DIR]   (from anywhere; default TARGET_DIR:
# target/code-size in the repository). Prints a Markdown table and, per set, which crates
# the bytes belong to.
#
# Why a link step: a Rust staticlib carries the whole of `core` and `compiler_builtins`
# (≈ 1,700 `.text` sections for the plain set), whether used or not, so its summed `.text`
# says nothing about the runtime. Linking it with `--gc-sections`, a version script that
# exports only the measured `deepwarp_check_*` entry points and `-u` for each of them keeps exactly
# the functions those entry points reach: the runtime's, plus what they pull from `core`
# (the panic and bounds-check paths and the formatting they use), libm and, with a network,
# nalgebra/simba/wide. `memcpy`/`memset` stay undefined (the C library's), so they are not
# counted. Two figures per set:
#   - step path: the entry points that load a model, make a state and step it
#     (`deepwarp_check_state_len`, `_real_size`, `_model_step`, `_forces_step`, and with their features
#     `_circular_step`, `_net_forward`, `_batch_correct`);
#   - everything the check crate exports: the above plus the on-target asset writer with the
#     Φ narrowing (`deepwarp_check_write_model`, `_write_model_phi`).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
T="${1:-$ROOT/target/code-size}"
mkdir -p "$T"
T="$(cd "$T" && pwd)"

for tool in cargo cc nm size python3; do
  command -v "$tool" > /dev/null || { echo "code_size.sh: '$tool' is not on PATH" >&2; exit 1; }
done

SETS=(
  "plain|"
  "warping|warping"
  "net-i8|net-i8"
  "everything|warping,net-f32,net-i16,net-i8,circular"
)
WORK="$T/code-size-work"
mkdir -p "$WORK"
RESULTS="$WORK/results.tsv"
: > "$RESULTS"

for entry in "${SETS[@]}"; do
  name="${entry%%|*}"
  features="${entry#*|}"
  args=(build -p deepwarp-nostd-check --profile nostd)
  [ -n "$features" ] && args+=(--features "$features")
  echo "== $name: cargo ${args[*]}" >&2
  if ! CARGO_TARGET_DIR="$T" cargo "${args[@]}"; then
    echo "code_size.sh: the build of set '$name' failed" >&2
    exit 1
  fi
  lib="$T/nostd/libdeepwarp_nostd_check.a"
  [ -f "$lib" ] || { echo "code_size.sh: $lib was not produced" >&2; exit 1; }
  exports=$(nm -g --defined-only "$lib" 2> /dev/null | awk '$2 == "T" && $3 ~ /^deepwarp_check_/ { print $3 }' | sort -u)
  [ -n "$exports" ] || { echo "code_size.sh: no deepwarp_check_* symbol in $lib" >&2; exit 1; }
  for scope in step all; do
    flags=()
    kept=()
    for s in $exports; do
      if [ "$scope" = step ] && [[ "$s" == deepwarp_check_write_model* ]]; then
        continue
      fi
      flags+=("-Wl,-u,$s")
      kept+=("$s;")
    done
    # Exported symbols are roots of --gc-sections: export exactly the kept entry points.
    printf '{ global: %s local: *; };\n' "${kept[*]}" > "$WORK/$scope.ver"
    so="$WORK/$name-$scope.so"
    if ! cc -shared -nostdlib -o "$so" -Wl,--gc-sections -Wl,--version-script="$WORK/$scope.ver" "${flags[@]}" "$lib"; then
      echo "code_size.sh: linking set '$name' ($scope) failed" >&2
      exit 1
    fi
    text=$(size -A "$so" | awk '$1 == ".text" { print $2 }')
    [ -n "$text" ] || { echo "code_size.sh: no .text in $so" >&2; exit 1; }
    nm -S -C --defined-only "$so" > "$WORK/$name-$scope.nm"
    printf '%s\t%s\t%s\t%s\n' "$name" "$features" "$scope" "$text" >> "$RESULTS"
  done
done

python3 - "$RESULTS" "$WORK" <<'PY'
import sys, re, collections
results, work = sys.argv[1], sys.argv[2]
rows = [l.rstrip("\n").split("\t") for l in open(results) if l.strip()]
text = {(n, s): int(t) for n, f, s, t in rows}
feats = {n: f for n, f, s, t in rows}
names = list(dict.fromkeys(n for n, *_ in rows))
plain = names[0]
print("| set | features | step path `.text` | Δ vs plain | everything exported `.text` | Δ vs plain |")
print("|---|---|---:|---:|---:|---:|")
for n in names:
    s, a = text[(n, "step")], text[(n, "all")]
    ds, da = s - text[(plain, "step")], a - text[(plain, "all")]
    print(f"| {n} | `{feats[n] or '(none)'}` | {s:,} | {ds:+,} | {a:,} | {da:+,} |")
# Attribution: each function symbol in .text counted once (aliases share an address) under
# the first crate its demangled path names; what no symbol covers is alignment padding.
crates = ["deepwarp_runtime", "deepwarp_nostd_check", "core", "libm", "nalgebra", "simba",
          "wide", "safe_arch", "postcard", "serde", "serde_core", "bytemuck", "compiler_builtins"]
group = {"nalgebra": "nalgebra/simba/wide", "simba": "nalgebra/simba/wide",
         "wide": "nalgebra/simba/wide", "safe_arch": "nalgebra/simba/wide",
         "serde": "serde/postcard", "serde_core": "serde/postcard", "postcard": "serde/postcard"}
print()
print("Step path `.text` by crate (bytes; a symbol counts under the first crate its demangled path names):")
print()
cols = ["deepwarp_runtime", "core", "libm", "nalgebra/simba/wide", "serde/postcard", "check-crate wrappers", "other crates", "padding"]
print("| set | " + " | ".join(cols) + " |")
print("|---|" + "---:|" * len(cols))
for n in names:
    seen, sums = set(), collections.Counter()
    for line in open(f"{work}/{n}-step.nm"):
        m = re.match(r"([0-9a-f]+) ([0-9a-f]+) ([tTwW]) (.*)", line.rstrip("\n"))
        if not m or m.group(1) in seen:
            continue
        seen.add(m.group(1))
        size, sym = int(m.group(2), 16), m.group(4)
        if sym.startswith("deepwarp_check_"):
            sums["check-crate wrappers"] += size
            continue
        hits = [(m.start(), c) for c in crates
                for m in [re.search(r"(?<![A-Za-z0-9_])" + c + "::", sym)] if m]
        c = min(hits)[1] if hits else "other crates"
        c = group.get(c, c)
        if c == "deepwarp_nostd_check":
            c = "check-crate wrappers"
        if c not in cols:
            c = "other crates"
        sums[c] += size
    sums["padding"] = text[(n, "step")] - sum(sums.values())
    print(f"| {n} | " + " | ".join(f"{sums[c]:,}" for c in cols) + " |")
PY
