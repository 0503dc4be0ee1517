#!/usr/bin/env python3
"""How often `cullbench compare` catches an injected slowdown (issue 30): copies of run NEW with
raw samples scaled by FACTOR, compared against run BASE.

    scripts/injection-rates.py BASE NEW FACTOR [FACTOR ...]

For each FACTOR: one copy per timed cell of NEW (every cell but the A/A yardstick) with only
that cell's raw samples scaled, then one copy with every cell scaled (a slowdown of shared code).
A cell is caught when compare's JSON calls it `slower`; the all-cells row also gives each
experiment's shared-change verdict. Prints one Markdown row per factor: cells caught one at a
time; of the cells whose reference was the scaled one, how many were called slower or faster
(their ratios moved; compare puts that down to the reference where its time is seen to move);
how many other cells were called; and cells caught (and compare's exit code) when all are scaled. Also
prints the A/A line (NEW against BASE unchanged). The copies are made by `cullbench merge`, in a
temporary folder removed at the end. CULLBENCH names the binary (default
target/release/cullbench).
"""
import csv
import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

CULLBENCH = os.environ.get("CULLBENCH", "target/release/cullbench")


def scale(folder, pick, factor):
    p = Path(folder) / "raw.csv"
    rows = list(csv.reader(io.StringIO(p.read_text())))
    head = rows[0]
    mesh, mode, t = head.index("mesh"), head.index("mode"), head.index("time_s")
    for r in rows[1:]:
        if r[mode] != "yardstick" and pick(r[mesh], r[mode]):
            r[t] = repr(float(r[t]) * factor)
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    p.write_text(out.getvalue())


def compare(base, new):
    o = subprocess.run([CULLBENCH, "compare", str(base), str(new), "--format", "json"], capture_output=True, text=True)
    if o.returncode not in (0, 1):
        sys.exit(f"injection-rates: compare failed ({o.returncode}): {o.stderr.strip()[-400:]}")
    j = json.loads(o.stdout)
    shared = "; ".join(f'{c["experiment"]} {c["verdict"] or "not judged"}' for c in j.get("shared", []))
    return o.returncode, {(c["mesh"], c["mode"]): c["verdict"] for c in j["cells"]}, shared


def references(folder):
    """Each cell's reference, from summary.csv: (mesh, mode) -> reference mode."""
    rows = csv.DictReader(io.StringIO((Path(folder) / "summary.csv").read_text()))
    return {(r["mesh"], r["mode"]): r["reference"] for r in rows}


def copy(new, to):
    o = subprocess.run([CULLBENCH, "merge", str(new), "--out", str(to)], capture_output=True, text=True)
    if o.returncode != 0:
        sys.exit(f"injection-rates: merge failed: {o.stderr.strip()[-400:]}")


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    base, new, factors = Path(sys.argv[1]), Path(sys.argv[2]), [float(f) for f in sys.argv[3:]]
    code, aa, shared = compare(base, new)
    cells = [c for c in sorted(aa) if c[1] != "yardstick"]
    called = sum(v in ("slower", "faster") for v in aa.values())
    print(f"A/A {new.name} against {base.name}: exit {code}, {called} of {len(cells)} cells slower or faster, shared "
          f"change: {shared or '-'}\n")
    print("| factor | one cell at a time: caught | its dependents called | other cells called | every cell scaled: "
          "caught | shared change | exit |")
    print("|---|---|---|---|---|---|---|")
    refs = references(new)
    with tempfile.TemporaryDirectory() as tmp:
        for f in factors:
            caught, deps, dep_called, others = 0, 0, 0, 0
            for i, cell in enumerate(cells):
                d = Path(tmp) / f"one-{f}-{i}"
                copy(new, d)
                scale(d, lambda m, o: (m, o) == cell, f)
                v = compare(base, d)[1]
                caught += v.get(cell) == "slower"
                for other, verdict in v.items():
                    if other == cell:
                        continue
                    dependent = other[0] == cell[0] and refs.get(other) == cell[1]
                    deps += dependent
                    called = verdict in ("slower", "faster")
                    dep_called += dependent and called
                    others += called and not dependent
            d = Path(tmp) / f"all-{f}"
            copy(new, d)
            scale(d, lambda m, o: True, f)
            code, v, shared = compare(base, d)
            every = sum(x == "slower" for x in v.values())
            print(f"| x{f:g} | {caught} of {len(cells)} | {dep_called} of {deps} | {others} | {every} of {len(cells)} | "
                  f"{shared or '-'} | {code} |")


if __name__ == "__main__":
    main()
