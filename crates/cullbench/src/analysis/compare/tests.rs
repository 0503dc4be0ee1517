//! The gate on simulated runs with known changes: per-round noise of 0.7 % (what the issue
//! measured on an idle 2-core machine: a 5 % change is then many SDs) or 2 % (this machine on a
//! noisy day), a run level of 0.5 %, a machine speed every render of a round shares.

use super::*;
use tracer::rng::SplitMix64;

fn normal(rng: &mut SplitMix64) -> f64 {
    let u = |r: &mut SplitMix64| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (a, b) = (u(rng), u(rng));
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

/// The cells of a simulated table: per mesh none, distance, bvh (scalar) and none-simd,
/// distance-simd, with their base times (seconds).
const CELLS: [(&str, &str, &str, f64); 5] = [
    ("none", "none", "scalar", 1.3),
    ("distance", "none", "scalar", 0.5),
    ("bvh", "none", "scalar", 0.004),
    ("none-simd", "none-simd", "simd", 0.25),
    ("distance-simd", "none-simd", "simd", 0.1),
];

fn summary(mesh: &str, mode: &str, reference: &str, kernel: &str) -> SummaryRow {
    SummaryRow {
        experiment: "t".into(),
        mesh: mesh.into(),
        mode: mode.into(),
        mode_kind: mode.trim_end_matches("-simd").into(),
        reference: reference.into(),
        kernel: kernel.into(),
        width: 8,
        height: 6,
        triangles: 10,
        time_median_s: 1.0,
        ratio_vs_ref: 1.0,
        ratio_ci_low: 1.0,
        ratio_ci_high: 1.0,
        image: format!("images/{mesh}__{mode}.png"),
        ..SummaryRow::default()
    }
}

/// One simulated run: 5 meshes, `rounds` rounds, per-round noise `sigma`, a run level of 0.5 %;
/// `scale(mesh, mode)` multiplies a cell's times (a change); `load` the rounds' load.
fn run_with(
    seed: u64,
    sigma: f64,
    rounds: u32,
    scale: &dyn Fn(&str, &str) -> f64,
    load: &dyn Fn(u32) -> f64,
) -> (Vec<Cell>, RawIndex) {
    run_at_level(seed, sigma, 0.005, rounds, scale, load)
}

/// [`run_with`] with a run level of SD `level` (each cell's, drawn once a run).
fn run_at_level(
    seed: u64,
    sigma: f64,
    level: f64,
    rounds: u32,
    scale: &dyn Fn(&str, &str) -> f64,
    load: &dyn Fn(u32) -> f64,
) -> (Vec<Cell>, RawIndex) {
    let mut rng = SplitMix64::new(seed);
    let dir = PathBuf::from(format!("run-{seed}"));
    let (mut cells, mut raw) = (Vec::new(), Vec::new());
    for m in 0..5 {
        let mesh = format!("m{m}");
        let levels: Vec<f64> = CELLS.iter().map(|_| level * normal(&mut rng)).collect();
        for rep in 0..rounds {
            let machine = 0.03 * normal(&mut rng);
            let mut push = |mode: &str, t: f64| {
                raw.push(RawRow {
                    experiment: "t".into(),
                    mesh: mesh.clone(),
                    mode: mode.into(),
                    angle_deg: None,
                    width: 8,
                    height: 6,
                    threads: 2,
                    repetition: rep,
                    position: 0,
                    time_s: t,
                    iterations: 1,
                    load_cores: Some(load(rep)),
                    passes: 1,
                })
            };
            // The machine's speed this round moves every render and the yardstick alike.
            push(crate::results::labels::YARDSTICK, 0.05 * (machine + 0.005 * normal(&mut rng)).exp());
            for (k, (mode, _, _, t)) in CELLS.iter().enumerate() {
                let noise = machine + levels[k] + sigma * normal(&mut rng);
                push(mode, t * scale(&mesh, mode) * noise.exp());
            }
        }
        for (mode, reference, kernel, _) in CELLS {
            cells.push((summary(&mesh, mode, reference, kernel), dir.clone()));
        }
    }
    (cells, RawIndex::from([(dir, raw)]))
}

/// A run on a quiet machine (0.7 % per round).
fn run(seed: u64, rounds: u32, scale: &dyn Fn(&str, &str) -> f64, load: &dyn Fn(u32) -> f64) -> (Vec<Cell>, RawIndex) {
    run_with(seed, 0.007, rounds, scale, load)
}

fn compare(a: &(Vec<Cell>, RawIndex), b: &(Vec<Cell>, RawIndex)) -> Vec<CompareRow> {
    compare_cells(&a.0, &b.0, Ok((&a.1, &b.1)), &Options::default(), |_, _| Some(0))
}

fn idle(_: u32) -> f64 {
    0.02
}

fn same(_: &str, _: &str) -> f64 {
    1.0
}

#[test]
fn a_a_comparisons_stay_within_the_false_discovery_rate() {
    // With no change anywhere, the false discovery rate (2 %) bounds the chance that a comparison
    // calls any cell: at most 2 of 100 pairs may.
    let mut calling = Vec::new();
    for seed in 0..100u64 {
        let sigma = if seed % 2 == 0 { 0.007 } else { 0.02 };
        let rows =
            compare(&run_with(2 * seed, sigma, 5, &same, &idle), &run_with(2 * seed + 1, sigma, 5, &same, &idle));
        let called: Vec<String> = rows
            .iter()
            .filter(|r| r.verdict == "slower" || r.verdict == "faster")
            .map(|r| format!("{} {} {:?} {:?}", r.mesh, r.mode, r.ratio, r.time))
            .collect();
        if !called.is_empty() {
            calling.push(format!("seed {seed}: {called:?}"));
        }
        assert!(rows.iter().all(|r| r.judged()), "seed {seed}: every cell judged");
    }
    assert!(calling.len() <= 2, "{} of 100 pairs call a cell: {calling:?}", calling.len());
    eprintln!("{} of 100 A/A pairs call a cell", calling.len());
}

#[test]
fn one_cell_five_percent_slower_is_caught() {
    // In copies of runs, one cell at a time made 5 % slower (25 cells, 4 runs): caught in at
    // least 90 % of the tries, and nothing else called slower (a changed reference's dependents'
    // ratios read faster, and are put down to their reference where its time is seen to move:
    // `a_reference_that_moved_is_not_read_as_its_cells_moving`).
    let (mut caught, mut tried) = (0, 0);
    for seed in [7, 8, 9, 10] {
        let a = run(seed, 5, &same, &idle);
        for (mesh, mode) in a.0.iter().map(|(r, _)| (r.mesh.clone(), r.mode.clone())) {
            let mut b = a.clone();
            for r in b.1.values_mut().flatten().filter(|r| r.mesh == mesh && r.mode == mode) {
                r.time_s *= 1.05;
            }
            let rows = compare(&a, &b);
            let me = rows.iter().find(|r| r.mesh == mesh && r.mode == mode).unwrap();
            caught += usize::from(me.verdict == "slower");
            tried += 1;
            let others = rows.iter().filter(|r| r.verdict == "slower" && r.mode != mode).count();
            assert_eq!(others, 0, "{mesh}/{mode}");
        }
    }
    assert!(caught * 10 >= tried * 9, "caught {caught} of {tried}");
}

#[test]
fn a_reference_a_shared_and_a_short_render_slowdown_are_caught() {
    let a = run(11, 5, &same, &idle);
    let slow = |f: &dyn Fn(&str, &str) -> bool| {
        let mut b = run(12, 5, &same, &idle);
        for r in b.1.values_mut().flatten().filter(|r| f(&r.mesh, &r.mode)) {
            r.time_s *= 1.10;
        }
        compare(&a, &b)
    };
    // The reference, `none`, 10 % slower: its time says so.
    let rows = slow(&|m, mode| m == "m0" && mode == "none");
    assert_eq!(rows.iter().find(|r| r.mesh == "m0" && r.mode == "none").unwrap().verdict, "slower");
    // Every render 10 % slower (code every cell shares): every cell slower, by its time.
    let rows = slow(&|_, mode| mode != crate::results::labels::YARDSTICK);
    assert!(rows.iter().all(|r| r.verdict == "slower"), "{:?}", rows.iter().map(|r| r.describe()).collect::<Vec<_>>());
    // A 4 ms render (the BVH) 10 % slower: judged like any other.
    let rows = slow(&|m, mode| m == "m2" && mode == "bvh");
    assert_eq!(rows.iter().find(|r| r.mesh == "m2" && r.mode == "bvh").unwrap().verdict, "slower");
}

#[test]
fn a_reference_that_moved_is_not_read_as_its_cells_moving() {
    let a = run(13, 8, &same, &idle);
    let changed = |f: &dyn Fn(&str, &str) -> f64| {
        let mut b = run(14, 8, &same, &idle);
        for r in b.1.values_mut().flatten() {
            r.time_s *= f(&r.mesh, &r.mode);
        }
        compare_all(&a.0, &b.0, Ok((&a.1, &b.1)), &Options::default(), |_, _| Some(0)).0
    };
    let cell =
        |rows: &[CompareRow], mode: &str| rows.iter().find(|r| r.mesh == "m1" && r.mode == mode).unwrap().clone();
    // `none` 10 % slower: `none` is slower; `distance` and `bvh`, whose ratios fell by the 9 % that
    // gives, are not faster, and say why; the SIMD cells (another reference) are untouched.
    let rows = changed(&|m, mode| if m == "m1" && mode == "none" { 1.10 } else { 1.0 });
    assert_eq!(cell(&rows, "none").verdict, "slower");
    for mode in ["distance", "bvh"] {
        let c = cell(&rows, mode);
        assert_eq!(c.ratio.as_ref().unwrap().verdict, Verdict::Faster, "{mode}: the ratio itself did fall");
        assert!(c.verdict != "faster" && c.verdict != "slower", "{mode}: {}", c.describe());
        assert!(c.reference_moved_pct.is_some_and(|p| (p - 10.0).abs() < 3.0), "{mode}: {:?}", c.reference_moved_pct);
        assert!(c.describe().contains("only because its reference moved +"), "{}", c.describe());
    }
    assert!(cell(&rows, "distance-simd").reference_moved_pct.is_none());
    assert!(rows.iter().filter(|r| r.verdict == "faster" || r.verdict == "slower").count() == 1);
    // `none` 10 % faster: its cells' ratios rose, and none of them is called slower (no exit 1 for
    // code that did not change).
    let rows = changed(&|m, mode| if m == "m1" && mode == "none" { 1.0 / 1.10 } else { 1.0 });
    assert_eq!(cell(&rows, "none").verdict, "faster");
    assert!(rows.iter().all(|r| r.verdict != "slower"), "{:?}", rows.iter().map(|r| r.describe()).collect::<Vec<_>>());
    // `none` 10 % slower and `distance` 10 % faster: the ratio moved more than the reference
    // explains, and the cell's own time moved with it: `distance` is faster.
    let rows = changed(&|m, mode| match (m, mode) {
        ("m1", "none") => 1.10,
        ("m1", "distance") => 1.0 / 1.10,
        _ => 1.0,
    });
    let c = cell(&rows, "distance");
    assert_eq!((c.verdict.as_str(), c.reference_moved_pct), ("faster", None), "{}", c.describe());
}

#[test]
fn a_busy_machine_is_inconclusive_and_unjudged_cells_say_why() {
    let a = run(21, 5, &same, &idle);
    // A hog over 2 of 5 rounds that made every render of them 40 % slower: those rounds are
    // left out (the load says which), and no verdict flips (3 rounds are wider: some cells go
    // from same to inconclusive, none to slower or faster).
    let busy2 = |rep: u32| if rep < 2 { 1.0 } else { 0.02 };
    let slow_busy = |b: &mut (Vec<Cell>, RawIndex), rounds: u32| {
        for r in b.1.values_mut().flatten().filter(|r| r.repetition < rounds) {
            r.time_s *= 1.4;
        }
    };
    let mut b = run(22, 5, &same, &busy2);
    slow_busy(&mut b, 2);
    let rows = compare(&a, &b);
    let flipped: Vec<String> =
        rows.iter().filter(|r| r.verdict == "slower" || r.verdict == "faster").map(|r| r.describe()).collect();
    assert!(flipped.is_empty(), "{flipped:?}");
    assert!(rows.iter().all(|r| r.judged() && !r.describe().contains("busy")));
    // Over 3 of 5: too many to leave out; every cell inconclusive, saying why.
    let busy3 = |rep: u32| if rep < 3 { 1.0 } else { 0.02 };
    let mut b = run(22, 5, &same, &busy3);
    slow_busy(&mut b, 3);
    let rows = compare(&a, &b);
    assert!(rows.iter().all(|r| r.verdict == "inconclusive"), "{:?}", rows[0].describe());
    assert!(rows[0].describe().contains("machine busy"), "{}", rows[0].describe());
    // Without raw samples, or with --no-timing: not judged, with the reason.
    let rows = compare_cells(&a.0, &a.0, Err("--no-timing".into()), &Options::default(), |_, _| Some(0));
    assert!(rows.iter().all(|r| !r.judged() && r.describe() == "not judged (--no-timing)"));
    // A reference without a yardstick in the runs (made before it): not judged, said why.
    let mut old = a.clone();
    for v in old.1.values_mut() {
        v.retain(|r| r.mode != crate::results::labels::YARDSTICK);
    }
    let rows = compare(&old, &old);
    let none = rows.iter().find(|r| r.mode == "none").unwrap();
    assert!(!none.judged() && none.not_judged.contains("yardstick"), "{none:?}");
    assert!(rows.iter().find(|r| r.mode == "distance").unwrap().judged());
}

#[test]
#[ignore]
fn rates() {
    for fdr in [0.05, 0.02, 0.01] {
        for sigma in [0.007, 0.015, 0.02] {
            let opts = Options { fdr, ..Default::default() };
            let (mut false_compares, mut caught, mut tried) = (0, 0, 0);
            for seed in 0..200u64 {
                let a = run_with(1000 + 2 * seed, sigma, 5, &same, &idle);
                let b = run_with(1001 + 2 * seed, sigma, 5, &same, &idle);
                let rows = compare_cells(&a.0, &b.0, Ok((&a.1, &b.1)), &opts, |_, _| Some(0));
                false_compares += usize::from(rows.iter().any(|r| r.verdict == "slower" || r.verdict == "faster"));
                if seed < 20 {
                    for (mesh, mode) in a.0.iter().map(|(r, _)| (r.mesh.clone(), r.mode.clone())) {
                        let mut c = a.clone();
                        for r in c.1.values_mut().flatten().filter(|r| r.mesh == mesh && r.mode == mode) {
                            r.time_s *= 1.05;
                        }
                        let rows = compare_cells(&a.0, &c.0, Ok((&a.1, &c.1)), &opts, |_, _| Some(0));
                        tried += 1;
                        caught +=
                            usize::from(rows.iter().any(|r| r.mesh == mesh && r.mode == mode && r.verdict == "slower"));
                    }
                }
            }
            eprintln!(
                "fdr {fdr} sigma {sigma}: A/A compares with a false call {false_compares}/200; \
                 one cell x1.05 caught {caught}/{tried}"
            );
        }
    }
}

/// Every timed render of `run` (not the yardstick) scaled by `f`: a change of shared code.
fn scaled(run: &(Vec<Cell>, RawIndex), f: f64, pick: &dyn Fn(&str, &str) -> bool) -> (Vec<Cell>, RawIndex) {
    let mut b = run.clone();
    for r in b.1.values_mut().flatten() {
        if r.mode != crate::results::labels::YARDSTICK && pick(&r.mesh, &r.mode) {
            r.time_s *= f;
        }
    }
    b
}

fn compare_shared(a: &(Vec<Cell>, RawIndex), b: &(Vec<Cell>, RawIndex)) -> (Vec<CompareRow>, Vec<SharedChange>) {
    compare_all(&a.0, &b.0, Ok((&a.1, &b.1)), &Options::default(), |_, _| Some(0))
}

#[test]
fn a_shared_slowdown_no_cell_can_show_is_seen_by_the_experiment() {
    // 4 % a round (this machine on a noisy day) and 8 rounds: no single cell sees 5 %, the
    // experiment's meshes together do, and every cell whose interval holds it says so.
    let noisy = |seed| run_with(seed, 0.04, 8, &same, &idle);
    let (mut seen, mut cells_alone) = (0, 0);
    for seed in 0..10u64 {
        let (a, b) = (noisy(100 + 2 * seed), noisy(101 + 2 * seed));
        let (rows, shared) = compare_shared(&a, &scaled(&b, 1.05, &|_, _| true));
        assert_eq!(shared.len(), 1, "one experiment");
        let s = &shared[0];
        assert_eq!((s.meshes, s.cells), (5, 25), "{s:?}");
        if s.verdict == Some(Verdict::Slower) {
            seen += 1;
            let flagged = rows.iter().filter(|r| r.verdict == "slower").count();
            assert!(flagged >= 20, "seed {seed}: {flagged} of 25 cells take the shared verdict");
            let r = rows.iter().find(|r| r.shared_pct.is_some()).expect("a cell takes the shared verdict");
            assert!(r.describe().contains("with its experiment's shared change, +"), "{}", r.describe());
        }
        // The same runs without the shared test: each cell on its own.
        cells_alone += rows.iter().filter(|r| r.verdict == "slower" && r.shared_pct.is_none()).count();
    }
    assert!(seen >= 9, "the shared 5 % seen in {seen} of 10 pairs");
    assert!(cells_alone <= 25, "cells alone caught {cells_alone} of 250: the test is not needed here");
}

#[test]
fn same_code_and_one_changed_cell_raise_no_shared_change() {
    let (mut called, mut judged) = (0, 0);
    for seed in 0..100u64 {
        let sigma = [0.007, 0.02, 0.04][seed as usize % 3];
        let a = run_with(300 + 2 * seed, sigma, 8, &same, &idle);
        let b = run_with(301 + 2 * seed, sigma, 8, &same, &idle);
        let (rows, shared) = compare_shared(&a, &b);
        judged += usize::from(shared[0].verdict.is_some());
        called += usize::from(matches!(shared[0].verdict, Some(Verdict::Slower | Verdict::Faster)));
        assert!(rows.iter().all(|r| r.shared_pct.is_none()), "seed {seed}");
        // One cell 30 % slower: the mesh medians hardly move.
        let (rows, shared) = compare_shared(&a, &scaled(&a, 1.3, &|m, mode| m == "m1" && mode == "distance"));
        assert_ne!(shared[0].verdict, Some(Verdict::Slower), "seed {seed}: {:?}", shared[0]);
        assert!(rows.iter().all(|r| r.shared_pct.is_none()), "seed {seed}");
    }
    assert_eq!((called, judged), (0, 100), "A/A shared changes called, of judged");
}

#[test]
fn the_shared_change_shows_the_yardsticks_own_move() {
    // The yardstick alone 4 % faster in the new run (what a build that moved the yardstick's code
    // would do): every cell reads about 4 % slower against it, and the line says the yardstick
    // itself moved by as much, so a reader can tell it from the renders (shared.rs says why the
    // move is not in the variance).
    let a = run(500, 8, &same, &idle);
    let mut b = a.clone();
    for r in b.1.values_mut().flatten().filter(|r| r.mode == crate::results::labels::YARDSTICK) {
        r.time_s *= 0.96;
    }
    let (_, shared) = compare_shared(&a, &b);
    let s = &shared[0];
    assert!((s.yardstick_pct + 4.0).abs() < 0.01 && (s.change_pct - 100.0 * (1.0 / 0.96 - 1.0)).abs() < 0.01, "{s:?}");
    assert!(s.describe().contains("the yardstick itself -4.0 %"), "{}", s.describe());
}

#[test]
fn a_shared_change_needs_three_idle_meshes() {
    let a = run(41, 8, &same, &idle);
    // Two meshes only: not judged, saying why.
    let two = |r: &(Vec<Cell>, RawIndex)| {
        let mut r = r.clone();
        r.0.retain(|(c, _)| c.mesh == "m0" || c.mesh == "m1");
        r
    };
    let (_, shared) = compare_shared(&two(&a), &two(&scaled(&a, 1.2, &|_, _| true)));
    assert_eq!(shared[0].verdict, None);
    assert!(shared[0].not_judged.contains("2 meshes") && shared[0].describe().contains("not judged"), "{shared:?}");
    // Three of five meshes busy in every round of the new run: left out, and too few remain.
    let busy = run(42, 8, &same, &|_| 1.0);
    let mut b = scaled(&a, 1.2, &|_, _| true);
    for r in b.1.values_mut().flatten().filter(|r| ["m0", "m1", "m2"].contains(&r.mesh.as_str())) {
        r.load_cores = busy.1.values().next().unwrap()[0].load_cores;
    }
    let (_, shared) = compare_shared(&a, &b);
    assert_eq!(shared[0].verdict, None, "{shared:?}");
    assert!(shared[0].not_judged.contains("3 of 5 meshes ran beside another"), "{}", shared[0].not_judged);
}

#[test]
fn a_simd_cells_level_may_move_between_runs_a_scalar_cells_may_not() {
    // Rounds that agree to 0.3 % and one cell's level higher in the new run: 4 % is within what a
    // SIMD cell's ratio moves between runs of one build (`TAU_FLOOR_SIMD`; an A/A pair of this
    // machine showed 4.5 %), 6 % of a scalar cell and 8 % of a SIMD one are changes.
    // A copy of the run with the cell's samples scaled: the other cells agree exactly, so the
    // comparison's own estimate of the between-run spread is at its floor.
    let a = run_with(51, 0.003, 8, &same, &idle);
    let b = a.clone();
    // The ratio's verdict (the time's floor is the same for every kernel).
    let verdict = |mode: &str, f: f64| {
        let rows = compare(&a, &scaled(&b, f, &|m, x| m == "m1" && x == mode));
        rows.iter().find(|r| r.mesh == "m1" && r.mode == mode).unwrap().ratio.clone().unwrap()
    };
    let simd = verdict("distance-simd", 1.045);
    assert_eq!(simd.verdict, Verdict::Inconclusive, "{simd:?}");
    assert!(simd.detectable_pct > 4.0, "{simd:?}");
    // Past the floor's reach both are slower.
    assert_eq!(verdict("distance", 1.06).verdict, Verdict::Slower, "{:?}", verdict("distance", 1.06));
    assert_eq!(verdict("distance-simd", 1.08).verdict, Verdict::Slower, "{:?}", verdict("distance-simd", 1.08));
}

#[test]
fn the_rounds_a_comparison_asks_for_agree_with_what_it_detects() {
    // Two noisy runs (2 % a round) of 8 rounds, judged at a minimum effect of 5 %: a quantity
    // detects 5 % exactly when the rounds it asks for are at most the 8 it has, and one that asks
    // for none (no number of rounds) detects it with none. A SIMD ratio is never in reach: its
    // between-run floor (1 % a run) alone is wider than 5 % allows at this level. (The count
    // takes the between-run SD from this pair's spread between cells, itself an estimate: a
    // pair of longer runs may find it wider, so the count is a guide, not a promise.)
    let run = |seed: u64, sigma: f64| run_at_level(seed, sigma, 0.001, 8, &same, &idle);
    let judged = |min_effect: f64, sigma: f64| {
        let (a, b) = (run(1, sigma), run(2, sigma));
        let opts = Options { min_effect, ..Options::default() };
        let rows = compare_cells(&a.0, &b.0, Ok((&a.1, &b.1)), &opts, |_, _| Some(0));
        let report = CompareReport {
            rows: rows.clone(),
            shared: Vec::new(),
            bad: false,
            timing_not_judged: None,
            options: opts,
            fingerprints: Default::default(),
            notes: Vec::new(),
        };
        (rows, report.rounds_hint())
    };
    // Each quantity: its count agrees with its detectable change. Returns how many have a count
    // that their 8 rounds already meet, how many a larger count, and how many none.
    let check = |rows: &[CompareRow]| {
        let (mut met, mut reach, mut out) = (0, 0, 0);
        for r in rows {
            for (t, is_ratio) in r.ratio.iter().map(|t| (t, true)).chain(r.time.iter().map(|t| (t, false))) {
                let sees = t.detectable_pct <= 5.0 + 1e-9;
                match t.rounds_to_detect {
                    Some(n) => {
                        assert_eq!(n <= 8, sees, "{} {}: asks {n} rounds, {t:?}", r.mesh, r.mode);
                        if sees { met += 1 } else { reach += 1 }
                    }
                    None => {
                        assert!(!sees, "{} {}: {t:?}", r.mesh, r.mode);
                        out += 1;
                    }
                }
                if is_ratio && r.mode.ends_with("-simd") {
                    assert_eq!(t.rounds_to_detect, None, "{} {}", r.mesh, r.mode);
                }
            }
        }
        (met, reach, out)
    };
    let (rows, hint) = judged(0.05, 0.02);
    let (_, reach, out) = check(&rows);
    assert!(reach > 0 && out > 0, "{reach} in reach, {out} not");
    // On a quiet machine (0.7 % a round) most already see it, and say so by their count.
    let (met, _, _) = check(&judged(0.05, 0.007).0);
    assert!(met >= 20, "{met} quantities see 5 % with the 8 rounds their count asks at most");
    let hint = hint.expect("cells that cannot see 5 %");
    assert!(hint.starts_with("to detect 5 % in the ") && hint.contains("rounds a run (median"), "{hint}");
    // At 2 %, the between-run floors alone (0.4 % for a ratio, 0.5 % for a time, each run's)
    // are wider than the effect allows: no number of rounds.
    let (rows, hint) = judged(0.02, 0.02);
    assert!(rows.iter().flat_map(|r| r.ratio.iter().chain(&r.time)).all(|t| t.rounds_to_detect.is_none()));
    let hint = hint.expect("cells that cannot see 2 %");
    assert!(hint.contains("with no number of rounds") && !hint.contains("rounds a run"), "{hint}");
}
