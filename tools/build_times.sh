#!/usr/bin/env bash
# Cold and incremental release build times of a checkout, wall and CPU (user + sys) seconds.
#
#   bash tools/build_times.sh [TREE] [TARGET_DIR]
#
# TREE defaults to this checkout; TARGET_DIR to a fresh temporary folder (a cold build).
# CPU seconds are the steadier figure on a shared machine: they do not grow when other work
# competes for the cores. Each incremental row touches one file and rebuilds the `deepwarp`
# binary. The file per stage is looked up in either layout (one precompute crate, or one
# crate per stage).
set -euo pipefail
TREE=$(cd "${1:-$(dirname "$0")/..}" && pwd)
export CARGO_TARGET_DIR=${2:-$(mktemp -d)}
cd "$TREE"

measure() { # label, command...
  local label=$1; shift
  local t
  t=$( { /usr/bin/time -f '%e %U %S' "$@" >/dev/null 2>/tmp/build_times.err; } 2>&1 | tail -1) || {
    cat /tmp/build_times.err >&2; exit 1; }
  tail -1 /tmp/build_times.err | awk -v l="$label" '{printf "| %s | %.1f | %.1f |\n", l, $1, $2 + $3}'
}
pick() { for f in "$@"; do [ -f "$f" ] && { echo "$f"; return; }; done; echo "none of $*" >&2; exit 1; }

echo "| build | wall s | CPU s |"
echo "|---|---|---|"
cargo fetch -q
measure "cold: runtime tests (\`cargo test -p deepwarp-runtime --no-run\`)" cargo test --release -q -p deepwarp-runtime --no-run
measure "cold: the \`deepwarp\` binary" cargo build --release -q --bin deepwarp
measure "cold: everything the tests need (\`--all-targets\`)" cargo build --release -q --all-targets
for f in "$(pick precompute/fem/src/solver/mod.rs precompute/src/solver/mod.rs)" \
         "$(pick precompute/eval/src/scene.rs precompute/src/scene.rs)" \
         "$(pick precompute/cli/src/cli/play.rs precompute/src/cli/play.rs)"; do
  touch "$f"
  measure "incremental: touch \`$f\`, the binary" cargo build --release -q --bin deepwarp
done
