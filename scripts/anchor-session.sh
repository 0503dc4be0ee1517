#!/usr/bin/env bash
# One measurement session against ../shared/anchors (issue 17): ROUNDS rounds, each running the C
# anchors and then the cullbench experiments of the same workload right after them, so that every
# cullbench figure has a reference measured minutes before it on the same machine. The rounds
# give the spread: scripts/anchor-ratios.py OUT prints each ratio as the median over the rounds
# with its min-max.
#
#   scripts/anchor-session.sh OUT [ROUNDS]        (ROUNDS defaults to 3)
#
# Environment: ANCHORS, the folder of the built anchors (default /tmp/cullbench-anchors; build
# them with scripts/build-anchors.sh); CULLBENCH, the binary, built with `--features embree`
# for the Embree experiment (default target/release/cullbench). Run it with nothing else on the
# machine: a compile or a helper beside it moves every figure.
#
# Without the anchors (a clone without ../shared/anchors beside it) the rounds run cullbench's
# side only, and scripts/anchor-ratios.py prints the ratios taken inside cullbench: the BVH
# against Embree in the same renderer, the project's own yardstick.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:?usage: scripts/anchor-session.sh OUT [ROUNDS]}"
rounds="${2:-3}"
anchors="${ANCHORS:-/tmp/cullbench-anchors}"
cb="${CULLBENCH:-target/release/cullbench}"
[ -x "$cb" ] || { echo "anchor-session: $cb is missing (see the header of $0)" >&2; exit 2; }
with_anchors=1
for b in "$anchors/brute_kernel" "$anchors/embree_bench"; do
  [ -x "$b" ] || with_anchors=0
done
if [ "$with_anchors" = 0 ]; then
  echo "anchor-session: no built anchors in $anchors (scripts/build-anchors.sh, from ../shared/anchors):" \
    "cullbench's side only; anchor-ratios.py prints the BVH against Embree inside cullbench" >&2
fi
if [ -e "$out" ]; then
  echo "anchor-session: $out exists; give a new folder" >&2
  exit 2
fi
mkdir -p "$out"
# The widest C kernels this CPU runs: AVX-512 where it has it, else AVX2 (scripts/build-anchors.sh).
isa=avx2
grep -qw avx512f /proc/cpuinfo && isa=avx512
{
  echo "commit $(git rev-parse HEAD)"
  "$cb" --version && echo "cpu: $(grep -m1 "model name" /proc/cpuinfo)"
  if [ "$with_anchors" = 1 ]; then echo "anchors $anchors (C kernels: $isa)"; else echo "anchors: none"; fi
  date -u
} > "$out/session.txt"
for r in $(seq 1 "$rounds"); do
  d="$out/r$r"
  mkdir -p "$d"
  [ "$with_anchors" = 1 ] && {
    date -u
    for wh in "320 240" "640 480"; do
      set -- $wh
      for n in 1692 3966 11002; do
        "$anchors/brute_kernel" --sphere "$n" --w "$1" --h "$2" --reps 5 --threads 2 \
          --kernels mt-$isa,dist-$isa,angle-$isa
      done
    done
  } > "$d/brute.txt" 2>&1
  "$cb" run experiments/anchor-kernels-320.toml --out "$d/kernels-320" >>"$d/progress.log" 2>&1
  "$cb" run experiments/anchor-kernels-640.toml --out "$d/kernels-640" >>"$d/progress.log" 2>&1
  [ "$with_anchors" = 1 ] && {
    date -u
    for n in 1692 3966 11002 100000 1000000; do
      "$anchors/embree_bench" --sphere "$n" --w 640 --h 480 --reps 5 --threads 2 --quality medium --modes 1
    done
  } > "$d/embree.txt" 2>&1
  "$cb" run experiments/anchor-bvh.toml --out "$d/bvh" >>"$d/progress.log" 2>&1
  "$cb" run experiments/anchor-embree.toml --out "$d/embree" >>"$d/progress.log" 2>&1
  echo "round $r done $(date -u)" >> "$out/session.txt"
done
date -u >> "$out/session.txt"
