#!/usr/bin/env bash
# Checks that a change leaves results bit for bit as they were: runs the small model with two
# cbdem binaries (before and after) on CPU f64 and on the GPU (lavapipe in practice) and
# compares events.csv and stress_strain.csv byte for byte.
#
#   scripts/same_outputs.sh BEFORE_BINARY AFTER_BINARY [SCENE] [GPU_STEPS]
#
# Build the "before" binary from the older commit, e.g.
#   git worktree add /tmp/before <rev> && cargo build --release --manifest-path /tmp/before/Cargo.toml
# GPU_STEPS (default: the whole scene) shortens the GPU runs, which crawl on a software adapter.
set -euo pipefail
before=$1
after=$2
scene=${3:-scenarios/small_k2.toml}
gpu_steps=${4:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0
run_both() {
    local label=$1
    shift
    for side in before after; do
        local bin=$before
        [ "$side" = after ] && bin=$after
        "$bin" run "$scene" --out "$work/$label-$side" --quiet --frames-every 0 "$@"
    done
    for f in events.csv stress_strain.csv; do
        if cmp -s "$work/$label-before/$f" "$work/$label-after/$f"; then
            echo "$label $f: identical ($(wc -l <"$work/$label-after/$f") lines)"
        else
            echo "$label $f: DIFFERENT"
            status=1
        fi
    done
}
# One thread: results are the same on any number, and a spinning team on a busy machine crawls.
run_both cpu-f64 --backend cpu --precision f64 --threads 1
if [ -n "$gpu_steps" ]; then
    run_both gpu --backend gpu --steps "$gpu_steps"
else
    run_both gpu --backend gpu
fi
exit $status
