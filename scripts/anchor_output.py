"""Parsing the output of ../shared/anchors' brute_kernel, for scripts/anchor-ratios.py and
scripts/predict-at-anchor-rates.py (one parser for both)."""
from pathlib import Path


def brute_rows(paths):
    """Every SIMD C kernel row (AVX-512 or AVX2) of brute_kernel's output in `paths`: (triangles, frame width, kernel,
    G tests/s), in file order. Lines that are not brute_kernel's (embree_bench's, set -x echoes)
    are skipped."""
    rows, key = [], None
    for line in (l for p in paths for l in Path(p).read_text().splitlines()):
        if line.startswith("# mesh") and "frame " in line:  # brute_kernel's header, not embree_bench's
            n = int(line.split(": ")[1].split(" triangles")[0])
            w = int(line.split("frame ")[1].split("x")[0])
            key = (n, w)
        parts = line.split()
        if key and len(parts) > 6 and parts[0].endswith(("-avx512", "-avx2")):
            rows.append((key[0], key[1], parts[0], float(parts[6])))
    return rows


def widest_isa(rows):
    """The widest SIMD instruction set among `rows`' kernels: "avx512" where the anchors ran their
    AVX-512 kernels (a CPU that has them), else "avx2" (a CPU without AVX-512, such as the AMD EPYC
    machines of 2026-12-21, runs the anchors' AVX2 kernels; scripts/build-anchors.sh)."""
    return "avx512" if any(r[2].endswith("-avx512") for r in rows) else "avx2"
