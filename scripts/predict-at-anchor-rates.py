#!/usr/bin/env python3
"""Predicts each brute-force cell's render time at the rates of ../shared/anchors' C kernels and
sets the prediction beside the measured median (issue 17).

    scripts/predict-at-anchor-rates.py BRUTE_TXT [BRUTE_TXT ...] RUN_DIR [RUN_DIR ...]

(the files are anchor outputs, the folders runs). Each BRUTE_TXT holds the output of `brute_kernel --kernels mt-ISA,dist-ISA,angle-ISA` for some
(ISA avx512, or avx2 where the CPU has no AVX-512; the widest in the files is used)
meshes and frame sizes (results/anchors/anchors-17.txt; other lines are ignored). The prediction of a cell is

    cull_tests / rate(predicate) + triangle_tests / rate(mt-avx512)

from the cell's own counters (summary.csv: every ray kind, every predicate evaluation and full
test) and the C kernels' rates in G tests/s, each the median over the anchor rows at the largest
frame size in the file. The predicate rate is dist-avx512 for `distance` and for `sphere` (the C
kernels have no sphere test; its per-triangle work, a cross product and a dot product against a
centre and a radius, is the distance test's plus one load and one multiply), angle-avx512 (the
sqrt-free form) for both angle forms. A prediction counts only the tests: no camera rays, shading
or image writes, so a render cannot meet it exactly. Cells without a brute-force kernel (bvh,
embree) are listed and left out of the sums.
"""
import csv
import statistics
import sys
from pathlib import Path

from anchor_output import brute_rows, widest_isa


def anchor_rates(paths):
    rows, all_rows = {}, brute_rows(paths)
    isa = widest_isa(all_rows)
    for _, w, kernel, g in all_rows:
        if kernel in (f"mt-{isa}", f"dist-{isa}", f"angle-{isa}"):
            rows.setdefault(w, {}).setdefault(kernel.rsplit("-", 1)[0], []).append(g)
    big = max(rows)
    return big, isa, {k: statistics.median(v) * 1e9 for k, v in rows[big].items()}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    brute = [a for a in sys.argv[1:] if Path(a).is_file()]
    runs = [a for a in sys.argv[1:] if Path(a).is_dir()]
    if not brute or not runs:
        sys.exit(__doc__)
    width, isa, rates = anchor_rates(brute)
    print(f"C kernel rates ({isa}; median over the anchors' meshes at width {width}), G tests/s: "
          + ", ".join(f"{k}-{isa} {v / 1e9:.2f}" for k, v in sorted(rates.items())))
    print("| run | mesh | cell | cull tests | full tests | predicted s | measured median s | ratio |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    pred_sum = meas_sum = 0.0
    for run in runs:
        for r in csv.DictReader(open(Path(run) / "summary.csv")):
            kind = r["mode_kind"]
            measured = float(r["time_median_s"])
            if kind in ("bvh", "embree"):
                print(f"| {Path(run).name} | {r['mesh']} | {r['mode']} | | | (no C kernel) | {measured:.3f} | |")
                continue
            pred_rate = {"distance": "dist", "sphere": "dist", "angle": "angle"}.get(kind)
            cull, full = int(r["cull_tests"]), int(r["triangle_tests"])
            predicted = (cull / rates[pred_rate] if pred_rate else 0.0) + full / rates["mt"]
            pred_sum += predicted
            meas_sum += measured
            print(f"| {Path(run).name} | {r['mesh']} | {r['mode']} | {cull:.3e} | {full:.3e} | {predicted:.3f} "
                  f"| {measured:.3f} | {measured / predicted:.2f} |")
    print(f"\nbrute-force cells: measured medians sum to {meas_sum:.2f} s, predictions to {pred_sum:.2f} s: "
          f"{meas_sum / pred_sum:.2f}x the prediction")


if __name__ == "__main__":
    main()
