#!/usr/bin/env bash
# Runs the paper's tables into results/latest/ (pass --quick for a one-minute version).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --release -- reproduce "$@"
