#!/usr/bin/env bash
# Are a refactor's results byte-identical? Builds git revision REV in a worktree of its own, runs
# the small model's first STEPS compressive steps (default 6000, the onset and a band's start)
# with REV's binary and with this checkout's, on CPU f64, CPU f32 and the GPU (the default
# adapter: lavapipe here), and a two-scene GPU ensemble sweep, and compares stress_strain.csv,
# events.csv and tip.csv. Exits 1 if any differs. GPU=0 leaves the GPU runs out (the CPU runs
# of the whole small model take seconds; lavapipe takes minutes per 6000 steps).
#
#   scripts/same_outputs.sh REV [SCENE]   (OLD_TARGET_DIR: where REV builds, default a fresh one)
set -euo pipefail
rev=${1:?usage: scripts/same_outputs.sh REV [SCENE]}
root=$(cd "$(dirname "$0")/.." && pwd)
scene=${2:-$root/scenarios/small_k2.toml}
steps=${STEPS:-6000}
work=$(mktemp -d)
git -C "$root" worktree add --detach "$work/old" "$rev" >/dev/null
trap 'git -C "$root" worktree remove --force "$work/old"' EXIT
echo "building $rev and this checkout…"
old_target=${OLD_TARGET_DIR:-$work/target}
CARGO_TARGET_DIR="$old_target" cargo build --release -q --manifest-path "$work/old/Cargo.toml"
cargo build --release -q --manifest-path "$root/Cargo.toml"
bins=("$old_target/release/cbdem" "$root/target/release/cbdem")
status=0
same() { # DIR_A DIR_B LABEL
    for f in stress_strain.csv events.csv tip.csv; do
        if cmp -s "$1/$f" "$2/$f"; then
            echo "$3 $f: identical ($(wc -l < "$1/$f") lines)"
        else
            echo "$3 $f: DIFFERS"
            status=1
        fi
    done
}
configs=("cpu f64" "cpu f32")
[ "${GPU:-1}" = 0 ] || configs+=("gpu f32")
for cfg in "${configs[@]}"; do
    read -r backend precision <<< "$cfg"
    flags=(--backend "$backend" --steps "$steps" --frames-every 0 --checkpoint-every 0 --quiet)
    [ "$backend" = cpu ] && flags+=(--precision "$precision" --threads 1)
    for k in 0 1; do
        "${bins[$k]}" run "$scene" --out "$work/run$k-$backend-$precision" "${flags[@]}"
    done
    same "$work/run0-$backend-$precision" "$work/run1-$backend-$precision" "$backend $precision"
done
[ "${GPU:-1}" = 0 ] && exit $status
# A GPU ensemble sweep of two scenes, each cut to STEPS compressive steps.
mkdir -p "$work/scenes"
for k in 0.5 2; do
    sed -e "s/^compressive_steps = .*/compressive_steps = $steps/" \
        "$root/scenarios/small_k$k.toml" > "$work/scenes/small_k$k.toml"
    printf '[output]\nframes_every = 0\n' >> "$work/scenes/small_k$k.toml"
done
for k in 0 1; do
    "${bins[$k]}" sweep "$work/scenes" --out "$work/sweep$k" --backend gpu > /dev/null 2>&1
done
for k in 0.5 2; do
    same "$work/sweep0/small_k$k" "$work/sweep1/small_k$k" "gpu ensemble small_k$k"
done
exit $status
