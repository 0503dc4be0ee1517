#!/bin/bash
# Issue 17 measurement session: anchors and cullbench runs back to back, nothing else running.
set -x
A=/tmp/cullbench-anchors
B=/work/runs/cullbench-ae8c4ad
OLD=/work/runs/cullbench-e049b94
R=/work/main/results
cd /work/main
mkdir -p /tmp/m17
{
date -u
for wh in "320 240" "640 480"; do set -- $wh
for n in 1692 3966 11002; do $A/brute_kernel --sphere $n --w $1 --h $2 --reps 5 --threads 2 --kernels mt-avx512,dist-avx512,angle-avx512; done
done
} > /tmp/m17/brute.txt 2>&1
$B run experiments/anchor-kernels-320.toml --out /tmp/m17/kernels-320
$B run experiments/anchor-kernels-640.toml --out /tmp/m17/kernels-640
{
date -u
for n in 1692 3966 11002 100000 1000000; do $A/embree_bench --sphere $n --w 640 --h 480 --reps 5 --threads 2 --quality medium --modes 1; done
} > /tmp/m17/embree.txt 2>&1
$B run experiments/anchor-bvh.toml --out /tmp/m17/bvh
$B run experiments/anchor-embree.toml --out /tmp/m17/embree
$OLD run experiments/ray-kinds.toml --out /tmp/m17/ray-kinds-before
$B run experiments/ray-kinds.toml --out /tmp/m17/ray-kinds-after
date -u > /tmp/m17/tables.start
$B run experiments/table1-fma-640.toml --out /tmp/m17/table1-fma
$B run experiments/table2-fma-640.toml --out /tmp/m17/table2-fma
date -u > /tmp/m17/tables.end
echo done > /tmp/m17/DONE
