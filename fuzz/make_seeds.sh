#!/usr/bin/env bash
# Seeds for the run_folder target, in its framing (see fuzz_targets/run_folder.rs), from every
# committed run folder (each folder under results/ with a manifest.toml): summary.csv, raw.csv,
# manifest.toml and the folder's smallest image. Writes fuzz/seeds/run_folder/ (not committed).
set -euo pipefail
cd "$(dirname "$0")"
out=seeds/run_folder
rm -rf "$out"
mkdir -p "$out"
sep=$'\n--8<--\n'
find ../results -name manifest.toml | sort | while read -r m; do
  d="$(dirname "$m")"
  name="$(printf '%s' "${d#../results/}" | tr / _)"
  png="$(ls -S "$d"/images/*.png 2>/dev/null | tail -n 1 || true)"
  {
    cat "$d/summary.csv" 2>/dev/null || true
    printf '%s' "$sep"
    cat "$d/raw.csv" 2>/dev/null || true
    printf '%s' "$sep"
    cat "$m"
    if [ -n "$png" ]; then
      printf '%s%s\n' "$sep" "$(basename "$png")"
      cat "$png"
    fi
  } >"$out/$name"
done
echo "make_seeds.sh: $(ls "$out" | wc -l) seeds in fuzz/$out"
