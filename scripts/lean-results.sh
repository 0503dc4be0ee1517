#!/usr/bin/env bash
# The committed copy of run folders (issue 32: results/ has a size budget, tests/record.rs):
# each folder keeps its manifests, CSVs, Markdown, PNG figures and enlarged differences; its
# renders and heatmaps (images/), REPORT.html and SVG figures are removed, and REPORT.md is
# rewritten to say so. `cullbench report FOLDER` writes REPORT.html and the SVGs again,
# `cullbench report --renders FOLDER` (from the repository root) the renders.
#
#   scripts/lean-results.sh results/reproduce results/sensitivity ...
#
# CULLBENCH names the binary (default: target/release/cullbench).
set -euo pipefail
cullbench="${CULLBENCH:-target/release/cullbench}"
for d in "$@"; do
  if [ ! -d "$d" ] || [ -L "$d" ]; then
    echo "lean-results: $d: not a folder" >&2
    exit 2
  fi
  find "$d" -type d -name images -prune -exec rm -r -- {} +
  "$cullbench" report -- "$d"
  # A folder of several runs (reproduce: table1/, table2/) has a report per run too: each is
  # written again, so that none links a render that is no longer there.
  find "$d" -mindepth 2 -name manifest.toml -printf '%h\0' | sort -zu | while IFS= read -r -d '' sub; do
    "$cullbench" report -- "$sub"
  done
  find "$d" -type f \( -name REPORT.html -o -name '*.svg' \) -delete
done
