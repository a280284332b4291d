#!/usr/bin/env bash
# The dragon threads bench (precompute/learn/benches/threads.rs) on a machine shared with
# other work: each of the bench's threads pinned to one core (the stepping thread and
# `rayon 0` on CPU 0, `team helper` and `rayon 1` on CPU 1), in a session autogroup of raised
# priority, with the interleaved comparison (`DEEPWARP_INTERLEAVED=1`) before criterion's
# cases. Unpinned, a thread woken while both cores are busy may be woken on its waker's core;
# at normal priority the other work's threads take turns on both cores.
#
# Usage: bash tools/threads_bench.sh [CRITERION ARGS]   (as root, for the negative autogroup
# nice; from anywhere). Needs `taskset` (util-linux). Prints the interleaved lines and
# criterion's time lines; the whole output is in target/threads-bench.log.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
bench=$(cargo bench -p deepwarp-learn --bench threads --no-run 2>&1 |
    sed -n 's/.*Executable benches\/threads.rs (\(.*\))/\1/p')
log="$target/threads-bench.log"
setsid bash -c "echo -15 > /proc/self/autogroup && exec env DEEPWARP_INTERLEAVED=1 $bench --bench $*" \
    > "$log" 2>&1 &
pid=$!
while kill -0 "$pid" 2> /dev/null; do
    for task in /proc/"$pid"/task/*; do
        case "$(cat "$task/comm" 2> /dev/null)" in
        "team helper" | "rayon 1") cpu=1 ;;
        *) cpu=0 ;;
        esac
        taskset -pc "$cpu" "${task##*/}" > /dev/null 2>&1 || true
    done
    sleep 0.2
done
wait "$pid"
grep -E 'fastest|time:' "$log"
