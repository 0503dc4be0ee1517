#!/usr/bin/env bash
# Copies a measurement session of scripts/anchor-session.sh into the repository with only what
# its figures rest on: session.txt, each round's anchor output (brute.txt, embree.txt) and
# progress.log, and of each cullbench run its manifest.toml, summary.csv, raw.csv and claims.md.
# The runs' images, plots and reports (about 8 MB a round, remade by `cullbench run`) stay out
# of git: a session with them was too large to submit.
#
#   scripts/keep-session.sh SESSION_DIR DEST_DIR
set -euo pipefail
src="${1:?usage: scripts/keep-session.sh SESSION_DIR DEST_DIR}"
dst="${2:?usage: scripts/keep-session.sh SESSION_DIR DEST_DIR}"
[ -e "$dst" ] && { echo "keep-session: $dst exists; give a new folder" >&2; exit 2; }
mkdir -p "$dst"
cp "$src/session.txt" "$dst/"
for r in "$src"/r*/; do
  r="${r%/}"
  d="$dst/$(basename "$r")"
  mkdir -p "$d"
  for f in brute.txt embree.txt progress.log; do
    [ -f "$r/$f" ] && cp "$r/$f" "$d/"
  done
  for run in "$r"/*/; do
    run="${run%/}"
    mkdir -p "$d/$(basename "$run")"
    for f in manifest.toml summary.csv raw.csv claims.md; do
      [ -f "$run/$f" ] && cp "$run/$f" "$d/$(basename "$run")/"
    done
  done
done
du -sh "$dst"
