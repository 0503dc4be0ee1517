#!/usr/bin/env bash
# Fans one experiment out over N shards with GNU parallel (one task per shard; on one machine the
# shards share its cores and disturb each other's times), then merges them into OUT:
#   scripts/shards-parallel.sh experiments/angle-sweep.toml 3 results/sweep
set -euo pipefail
exp=$1 n=$2 out=$3
cd "$(dirname "$0")/.."
cargo build --release
exec ./target/release/cullbench run "$exp" --shards "$n" --engine parallel --jobs "$n" --out "$out"
