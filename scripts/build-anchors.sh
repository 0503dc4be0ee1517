#!/usr/bin/env bash
# Builds ../shared/anchors into $OUT_DIR (default /tmp/cullbench-anchors), on any x86_64 machine of
# this kind. On a CPU with AVX-512 it runs the anchors' own build.sh unchanged. On one without
# (the AMD EPYC machines seen from 2026-12-21 have AVX2 and FMA only), their build.sh fails:
# `-march=native` refuses the AVX-512 intrinsics. Then this script compiles a temporary copy in
# which each AVX-512 kernel function is marked with an AVX-512 target attribute, so the file compiles and the
# AVX2 and scalar kernels (the ones this CPU can run: `--kernels mt-avx2,dist-avx2,angle-avx2`)
# are built exactly as build.sh builds them. Nothing of the anchors is kept in this repository;
# the copy lives in $OUT_DIR. Calling an AVX-512 kernel on such a CPU would stop with SIGILL.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
src="${ANCHORS_SRC:-$here/../shared/anchors}"
out="${OUT_DIR:-/tmp/cullbench-anchors}"
if grep -qw avx512f /proc/cpuinfo; then
  OUT_DIR="$out" bash "$src/build.sh"
  exit 0
fi
mkdir -p "$out"
if ! ldconfig -p | grep -q libembree3; then
  apt-get update -qq && apt-get install -y -qq libembree-dev
fi
gcc -O3 -march=native -fopenmp "$src/embree_bench.c" -o "$out/embree_bench" -lembree3 -lm
cp "$src/common.h" "$out/common.h"
sed -E 's/^static (void|int) ([a-z]+_avx512[a-z_]*)\(/__attribute__((target("avx512f,avx512dq,avx512bw,avx512vl"))) static \1 \2(/' \
  "$src/brute_kernel.c" > "$out/brute_kernel_noavx512.c"
gcc -O3 -march=native -fopenmp "$out/brute_kernel_noavx512.c" -o "$out/brute_kernel" -lm
echo "built $out/embree_bench and $out/brute_kernel (no AVX-512 on this CPU: run its *-avx2 kernels)"
