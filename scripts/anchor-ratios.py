#!/usr/bin/env python3
"""The ratios of issue 17 from one session of scripts/anchor-session.sh, each round against the
anchors run just before it in the same round, as the median over the rounds with its min-max.

    scripts/anchor-ratios.py SESSION_DIR

Rates, all from the files of a round (rK/):
- brute force: cullbench's G tests/s is `triangle_tests / time_median_s` for `none` and
  `cull_tests / time_median_s` for `distance` (every test of the whole render: primary and shadow
  rays, camera rays, shading and the image write included); the C rate is brute_kernel's
  `Gtests/s` (primary rays only, a bare loop) for mt-ISA and dist-ISA (ISA the widest the round's
  anchors ran: avx512, or avx2 on a CPU without AVX-512), same mesh, same frame;
- BVH and Embree in cullbench: `rays_total / time_median_s`, the BVH from anchor-bvh (rK/bvh),
  Embree from anchor-embree (rK/embree), whose own BVH rows give the BVH / Embree ratio with both
  in the same run;
  Embree alone: embree_bench's `ray1` row, (primary rays + hits) / (prim_ms + shadow_ms), as it
  sends a shadow ray from every hit;
- build: cullbench's `preprocess_s` (median of `repetitions` warm preparations; runs before it
  existed hold the cold one) against embree_bench's `build_ms` (median of its builds), MEDIUM.
Prints Markdown tables.

A session run without the anchors (no brute.txt or embree.txt in its rounds: a clone without
../shared/anchors) gives the ratios taken inside cullbench only: the BVH against Embree in the same
renderer, and the build times of the two.
"""
import csv
import statistics
import sys
from pathlib import Path

from anchor_output import brute_rows, widest_isa


def brute_rates(path):
    """{(n, w): {kernel: Gtests/s}} from brute_kernel's output."""
    rates, rows = {}, brute_rows([path])
    for n, w, kernel, g in rows:
        rates.setdefault((n, w), {})[kernel] = g
    return rates, widest_isa(rows)


def embree_alone(path):
    """{n: (Mrays/s, build_ms)} from embree_bench's output (mode ray1)."""
    out, n = {}, None
    for line in Path(path).read_text().splitlines():
        if line.startswith("# mesh"):
            n = int(line.split(": ")[1].split(" triangles")[0])
        parts = line.split()
        if n and len(parts) > 9 and parts[2] == "ray1":
            build_ms, prim_ms, shadow_ms, hits = float(parts[3]), float(parts[4]), float(parts[6]), int(parts[8])
            rays = hits + int(round(float(parts[5]) * 1e3 * prim_ms))  # prim_Mray/s * prim_ms = primary rays
            out[n] = (rays / (prim_ms + shadow_ms) / 1e3, build_ms)
    return out


def summary(path):
    return list(csv.DictReader(open(path)))


def spread(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "-"
    return f"{statistics.median(xs):.2f}x [{min(xs):.2f}-{max(xs):.2f}]"


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    session = Path(sys.argv[1])
    rounds = sorted(p for p in session.glob("r*") if p.is_dir())
    # A round still running (or cut short) has not written every run's summary: left out, said.
    with_anchors = any((r / "brute.txt").exists() or (r / "embree.txt").exists() for r in rounds)
    need = [f"{n}/summary.csv" for n in ("kernels-320", "kernels-640", "bvh", "embree")]
    if with_anchors:
        need += ["brute.txt", "embree.txt"]
    partial = [r for r in rounds if not all((r / f).exists() for f in need)]
    for r in partial:
        print(f"anchor-ratios: {r.name} is incomplete (a round still running?); left out", file=sys.stderr)
    rounds = [r for r in rounds if r not in partial]
    if not rounds:
        sys.exit(f"anchor-ratios: no round folders (r1, r2, ...) in {session}")
    if not with_anchors:
        return own_only(session, rounds)
    brute, bvh, inside, alone_ratio, build, isas = {}, {}, {}, {}, {}, set()
    for r in rounds:
        c, isa = brute_rates(r / "brute.txt")
        isas.add(isa)
        for w in (320, 640):
            for row in summary(r / f"kernels-{w}" / "summary.csv"):
                n, t = int(row["triangles"]), float(row["time_median_s"])
                kind = row["mode_kind"]
                tests = float(row["triangle_tests"] if kind == "none" else row["cull_tests"])
                ck = f"mt-{isa}" if kind == "none" else f"dist-{isa}"
                ours = tests / t / 1e9
                theirs = c.get((n, w), {}).get(ck)
                brute.setdefault((kind, row["kernel"], w, n), []).append(ours / theirs if theirs else None)
        e = embree_alone(r / "embree.txt")
        # name of the run folder -> {(mode, n): (Mrays/s, preprocess ms)}
        cb = {}
        for name in ("bvh", "embree"):
            p = r / name / "summary.csv"
            if p.exists():
                for row in summary(p):
                    v = (float(row["rays_total"]) / float(row["time_median_s"]) / 1e6, float(row["preprocess_s"]) * 1e3)
                    cb.setdefault(name, {})[(row["mode"], int(row["triangles"]))] = v
        own, both = cb.get("bvh", {}), cb.get("embree", {})
        for n, (mr, bms) in e.items():
            if ("bvh", n) in own:
                bvh.setdefault(n, []).append(own[("bvh", n)][0] / mr)
                build.setdefault(n, []).append(own[("bvh", n)][1] / bms)
            if ("embree", n) in both:
                inside.setdefault(n, []).append(both[("embree", n)][0] / mr)
            if ("bvh", n) in both and ("embree", n) in both:
                alone_ratio.setdefault(n, []).append(both[("bvh", n)][0] / both[("embree", n)][0])
    print(f"Session {session}: {len(rounds)} rounds; median [min-max] over the rounds, each against its own round's anchors.\n")
    print("| cell | frame | " + " | ".join(f"{n:,} tris" for n in (1692, 3966, 11002)) + " |")
    print("|---|---|---|---|---|")
    if len(isas) > 1:
        sys.exit(f"anchor-ratios: the rounds ran different C kernels ({sorted(isas)}); one session, one machine")
    isa = isas.pop()
    # `eye` is `fma` but for the distance comparison of primary and shadow rays (a shared-point form with
    # one dot product per triangle, not the C loop's computation): only its distance cells.
    for kind, ck in (("none", f"mt-{isa}"), ("distance", f"dist-{isa}")):
        for kernel in ("simd", "fma", "eye"):
            if kernel == "eye" and kind == "none":
                continue
            for w in (320, 640):
                cells = [spread(brute.get((kind, kernel, w, n), [])) for n in (1692, 3966, 11002)]
                if kernel == "eye" and not any(brute.get((kind, kernel, w, n)) for n in (1692, 3966, 11002)):
                    continue  # sessions before the eye kernel
                print(f"| {kind}-{kernel} / C {ck} | {w}x{w * 3 // 4} | " + " | ".join(cells) + " |")
    sizes = sorted(set(bvh) | set(inside))
    print("\n| 640x480 | " + " | ".join(f"{n:,}" for n in sizes) + " |")
    print("|---|" + "---|" * len(sizes))
    print("| BVH in cullbench / Embree alone (rays/s) | " + " | ".join(spread(bvh.get(n, [])) for n in sizes) + " |")
    print("| Embree in cullbench / Embree alone | " + " | ".join(spread(inside.get(n, [])) for n in sizes) + " |")
    print("| BVH / Embree, both in cullbench | " + " | ".join(spread(alone_ratio.get(n, [])) for n in sizes) + " |")
    print("| BVH build / Embree MEDIUM build (time) | " + " | ".join(spread(build.get(n, [])) for n in sizes) + " |")


def own_only(session, rounds):
    """The session without anchors: the BVH against Embree, both in cullbench's runs of anchor-embree."""
    speed, build = {}, {}
    for r in rounds:
        rows = {(row["mode"], int(row["triangles"])): row for row in summary(r / "embree" / "summary.csv")}
        for (mode, n), row in rows.items():
            e = rows.get(("embree", n))
            if mode != "bvh" or e is None:
                continue
            rate = lambda x: float(x["rays_total"]) / float(x["time_median_s"])
            speed.setdefault(n, []).append(rate(row) / rate(e))
            build.setdefault(n, []).append(float(row["preprocess_s"]) / float(e["preprocess_s"]))
    sizes = sorted(speed)
    print(f"Session {session}: {len(rounds)} rounds without the anchors; median [min-max] over the rounds.\n")
    print("| 640x480 | " + " | ".join(f"{n:,}" for n in sizes) + " |")
    print("|---|" + "---|" * len(sizes))
    print("| BVH / Embree, both in cullbench (rays/s) | " + " | ".join(spread(speed[n]) for n in sizes) + " |")
    print("| BVH build / Embree build in cullbench (time) | " + " | ".join(spread(build[n]) for n in sizes) + " |")


if __name__ == "__main__":
    main()
