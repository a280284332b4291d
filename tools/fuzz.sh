#!/usr/bin/env bash
# Fuzzes Model::from_bytes and a few steps (runtime/fuzz, nightly + cargo-fuzz).
#
#   bash tools/fuzz.sh [RUNS]        (default 1000000 executions)
#
# Seeds the corpus with valid assets (the correction fixture's f32, i16 and i8 network
# assets, written by the tests crate), then runs libFuzzer for RUNS executions. A crash or
# panic stops the run with a non-zero exit and leaves the input under runtime/fuzz/artifacts/.
# Needs `rustup toolchain install nightly` and `cargo install cargo-fuzz`; CI does not run it.
set -euo pipefail
RUNS=${1:-1000000}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CORPUS="$ROOT/runtime/fuzz/corpus"
mkdir -p "$CORPUS"
DEEPWARP_CORRECTION_ASSETS="$CORPUS" cargo test --release -q -p deepwarp-tests \
  --test runtime_correction write_timing_assets -- --ignored >/dev/null
cd "$ROOT/runtime/fuzz"
CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target/fuzz} \
  cargo +nightly fuzz run model_steps "$CORPUS" -- -runs="$RUNS" -max_len=32768 -print_final_stats=1
