#!/usr/bin/env bash
# Fans one experiment out over N shards with GNU parallel (one process per shard; on a cluster,
# give each shard its own machine), then merges them.
#   scripts/shards-parallel.sh experiments/angle-sweep.toml 3 results/sweep
set -euo pipefail
exp=$1 n=$2 out=$3
cd "$(dirname "$0")/.."
cargo build --release
seq 1 "$n" | parallel --halt now,fail=1 ./target/release/cullbench run "$exp" --shard {}/"$n" --out "$out/shard-{}"
./target/release/cullbench merge "$out"/shard-* --out "$out/merged"
