"""Parsing the output of ../shared/anchors' brute_kernel, for scripts/anchor-ratios.py and
scripts/predict-at-anchor-rates.py (one parser for both)."""
from pathlib import Path


def brute_rows(paths):
    """Every C kernel row of brute_kernel's output in `paths`: (triangles, frame width, kernel,
    G tests/s), in file order. Lines that are not brute_kernel's (embree_bench's, set -x echoes)
    are skipped."""
    rows, key = [], None
    for line in (l for p in paths for l in Path(p).read_text().splitlines()):
        if line.startswith("# mesh") and "frame " in line:  # brute_kernel's header, not embree_bench's
            n = int(line.split(": ")[1].split(" triangles")[0])
            w = int(line.split("frame ")[1].split("x")[0])
            key = (n, w)
        parts = line.split()
        if key and len(parts) > 6 and parts[0].endswith("-avx512"):
            rows.append((key[0], key[1], parts[0], float(parts[6])))
    return rows
