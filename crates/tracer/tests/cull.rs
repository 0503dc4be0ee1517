//! Table-driven checks of every culling predicate against the full triangle test on seeded random
//! rays and triangles, including rays that start on a triangle (as secondary rays do) and rays
//! aimed exactly at a vertex (the paper's worst case, its Figure 3 (c)).

use glam::Vec3;
use tracer::cull::{
    EyeTable, angle_acos_pass, angle_cos_pass, bounding_spheres, distance_pass, eye_pass, reach_sq, sphere_pass,
};
use tracer::rng::SplitMix64;
use tracer::triangle::intersect_triangle;

struct Case {
    origin: Vec3,
    dir: Vec3,
    v: [Vec3; 3],
}

/// Seeded cases: triangles of sizes 1e-3 to 1e2 at positions up to 100 away, rays from a random
/// origin towards a random point of the triangle (or near it), from a point on the triangle in a
/// random direction, in a random direction near it, or exactly at one of its vertices.
fn cases(n: usize, seed: u64) -> Vec<Case> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|k| {
            let scale = 10f32.powf(rng.range(-3.0, 2.0));
            let c = Vec3::new(rng.range(-100.0, 100.0), rng.range(-100.0, 100.0), rng.range(-100.0, 100.0));
            let v = [c + scale * rng.unit_vec3(), c + scale * rng.unit_vec3(), c + scale * rng.unit_vec3()];
            let (r1, r2) = (rng.next_f32(), rng.next_f32());
            let (b1, b2) = if r1 + r2 > 1.0 { (1.0 - r1, 1.0 - r2) } else { (r1, r2) };
            let on_tri = v[0] + b1 * (v[1] - v[0]) + b2 * (v[2] - v[0]);
            match k % 5 {
                // From far away towards a point of the triangle, jittered (some miss).
                0 | 1 => {
                    let origin = c + rng.range(0.5, 200.0) * scale * rng.unit_vec3();
                    let target = on_tri + rng.range(0.0, 0.3) * scale * rng.unit_vec3();
                    Case { origin, dir: (target - origin).normalize(), v }
                }
                // Starting on the triangle, random direction (a secondary ray off a neighbour).
                2 => Case { origin: on_tri + 1e-4 * scale * rng.unit_vec3(), dir: rng.unit_vec3(), v },
                // A random ray near the triangle, mostly missing it: what culling is for.
                3 => Case { origin: c + rng.range(0.5, 50.0) * scale * rng.unit_vec3(), dir: rng.unit_vec3(), v },
                // Aimed exactly at a vertex other than the first: the farthest a hit can be from it.
                _ => {
                    let origin = c + rng.range(0.5, 50.0) * scale * rng.unit_vec3();
                    let target = v[1 + (rng.next_u64() % 2) as usize];
                    Case { origin, dir: (target - origin).normalize(), v }
                }
            }
        })
        .collect()
}

fn full_hit(c: &Case) -> bool {
    intersect_triangle(c.origin, c.dir, c.v[0], c.v[1] - c.v[0], c.v[2] - c.v[0], 0.0, f32::INFINITY).is_some()
}

#[test]
fn distance_never_rejects_a_hit() {
    let cs = cases(200_000, 1);
    let (mut hits, mut rejected_misses) = (0, 0);
    for c in &cs {
        let r2 = reach_sq(&c.v, &[[0, 1, 2]])[0];
        let pass = distance_pass(c.origin, c.dir, c.dir.length_squared(), c.v[0], r2);
        if full_hit(c) {
            hits += 1;
            assert!(pass, "distance rejected a hit: origin {} dir {} tri {:?}", c.origin, c.dir, c.v);
        } else if !pass {
            rejected_misses += 1;
        }
    }
    // The table is not vacuous: many hits, and the test does reject many misses.
    assert!(hits > 40_000, "only {hits} hits");
    assert!(rejected_misses > 10_000, "only {rejected_misses} rejections");
}

/// The `eye` kernel's shared-origin form (`(d . w)^2 >= |w|^2 - reach^2`, from a table built for
/// the ray's origin) never rejects a hit, and passes every triangle the exact comparison (in f64)
/// passes: its slack covers the cancellation. It rejects misses too, and on these cases (origins
/// up to 10^4 triangle sizes away) it decides as the cross-product form does but for a few.
#[test]
fn eye_form_never_rejects_a_hit_or_what_the_exact_comparison_passes() {
    let cs = cases(200_000, 7);
    let (mut hits, mut rejected_misses, mut differ) = (0, 0, 0);
    for c in &cs {
        let r2 = reach_sq(&c.v, &[[0, 1, 2]])[0];
        let [x, y, z] = [[c.v[0].x], [c.v[0].y], [c.v[0].z]];
        let table = EyeTable::new([&x, &y, &z], &[r2], c.origin);
        let inf = f32::INFINITY;
        assert!(table.matches(c.origin, c.dir, inf) && !table.matches(c.origin + Vec3::X, c.dir, inf));
        let du = c.dir * (1.0 / c.dir.length_squared().sqrt());
        let w = Vec3::new(table.wx[0], table.wy[0], table.wz[0]);
        let pass = eye_pass(du, w, table.k[0]);
        // The exact distance of v0 from the line, from the same f32 inputs.
        let (o, d, v) = (c.origin.as_dvec3(), c.dir.as_dvec3(), c.v[0].as_dvec3());
        let exact = d.cross(v - o).length_squared() / d.length_squared() <= r2 as f64;
        assert!(pass || !exact, "eye form rejected an exact pass: origin {} dir {} tri {:?}", c.origin, c.dir, c.v);
        if full_hit(c) {
            hits += 1;
            assert!(pass, "eye form rejected a hit: origin {} dir {} tri {:?}", c.origin, c.dir, c.v);
        } else if !pass {
            rejected_misses += 1;
        }
        differ += (pass != distance_pass(c.origin, c.dir, c.dir.length_squared(), c.v[0], r2)) as usize;
    }
    assert!(hits > 40_000, "only {hits} hits");
    assert!(rejected_misses > 10_000, "only {rejected_misses} rejections");
    assert!(differ <= cs.len() / 1000, "{differ} of {} decisions differ from the cross-product form", cs.len());
}

/// Where the shared-origin form cancels: lines that pass just inside a vertex's reach (by 1e-5 of
/// it down to 1e-3) from eyes 10 to 10^4 reaches away. The exact comparison passes them all, so
/// the form must too: without its slack it rejects many of them.
#[test]
fn eye_form_slack_covers_lines_just_inside_the_reach_of_far_vertices() {
    let mut rng = SplitMix64::new(3);
    let mut checked = 0;
    for k in 0..100_000 {
        let r = 10f32.powf(rng.range(-3.0, 1.0));
        let v0 = Vec3::new(rng.range(-50.0, 50.0), rng.range(-50.0, 50.0), rng.range(-50.0, 50.0));
        let dist = 10f32.powf(rng.range(1.0, 4.0)) * r;
        let eye = v0 + dist * rng.unit_vec3();
        // A point at `inside * r` from v0, square to the line of sight: the line through it.
        let sight = (v0 - eye).normalize();
        let side = sight.cross(rng.unit_vec3()).normalize();
        let inside = 1.0 - 10f32.powf(rng.range(-5.0, -3.0));
        let target = v0 + inside * r * side;
        let dir = if k % 2 == 0 { (target - eye).normalize() } else { target - eye };
        let r2 = r * r;
        let (o, d, v) = (eye.as_dvec3(), dir.as_dvec3(), v0.as_dvec3());
        if d.cross(v - o).length_squared() / d.length_squared() > r2 as f64 {
            continue; // rounding of the inputs put it outside
        }
        let table = EyeTable::new([&[v0.x], &[v0.y], &[v0.z]], &[r2], eye);
        let du = dir * (1.0 / dir.length_squared().sqrt());
        let w = Vec3::new(table.wx[0], table.wy[0], table.wz[0]);
        assert!(eye_pass(du, w, table.k[0]), "rejected: v0 {v0} eye {eye} dir {dir} reach {r}");
        checked += 1;
    }
    assert!(checked > 90_000, "only {checked} cases inside the reach");
}

/// A light's table, on shadow rays as the renderer makes them (from a point `p` of the mesh,
/// direction `(light - p) / dist`, segment end `dist`): each takes the table (its end is within
/// the band of the light), and the form passes every triangle the exact comparison with the ray's
/// own line passes, for lines just inside the reach; with no band (a table for rays from the
/// light only) the same form on the same lines rejects some of them. Rays that end elsewhere or
/// have no end do not take it.
#[test]
fn light_table_takes_shadow_rays_and_its_band_covers_them() {
    let mut rng = SplitMix64::new(5);
    let (mut checked, mut rejected_without_band) = (0, 0);
    for k in 0..50_000 {
        let r = 10f32.powf(rng.range(-3.0, 0.0));
        let v0 = Vec3::new(rng.range(-20.0, 20.0), rng.range(-20.0, 20.0), rng.range(-20.0, 20.0));
        // A line along `u` passing just inside v0's reach at `c`; the light on it a few reaches
        // from v0 or far away, the shadow ray's origin far back along it (where the rounding of
        // the ray's end point, not the slack, decides).
        let u = rng.unit_vec3();
        let side = u.cross(rng.unit_vec3()).normalize();
        let c = v0 + (1.0 - 10f32.powf(rng.range(-4.0, -2.0))) * r * side;
        let ahead = if k % 2 == 0 { rng.range(1.0, 5.0) * r } else { rng.range(1.0, 200.0) };
        let light = c + ahead * u;
        let p = c - rng.range(1.0, 200.0) * u;
        let to_light = light - p;
        let dist = to_light.length();
        let dir = to_light / dist;
        let r2 = r * r;
        let (o, d, v) = (p.as_dvec3(), dir.as_dvec3(), v0.as_dvec3());
        if d.cross(v - o).length_squared() / d.length_squared() > r2 as f64 {
            continue;
        }
        // Shadow rays start on the mesh: its second vertex is the ray's origin (the band is
        // relative to the mesh's extent from the light).
        let v0s = [&[v0.x, p.x][..], &[v0.y, p.y][..], &[v0.z, p.z][..]];
        let table = EyeTable::toward(v0s, &[r2, r2], light);
        assert!(table.matches(p, dir, dist), "shadow ray from {p} to {light} not taken");
        assert!(!table.matches(p, dir, f32::INFINITY) && !table.matches(p, dir, 0.5 * dist));
        let w = Vec3::new(table.wx[0], table.wy[0], table.wz[0]);
        assert!(eye_pass(dir, w, table.k[0]), "rejected: v0 {v0} light {light} p {p} reach {r}");
        let bare = EyeTable::with_band(v0s, &[r2, r2], light, 0.0);
        rejected_without_band += !eye_pass(dir, w, bare.k[0]) as usize;
        checked += 1;
    }
    assert!(checked > 40_000, "only {checked} cases inside the reach");
    assert!(rejected_without_band > 100, "the band was never needed ({rejected_without_band})");
}

/// An empty table matches no ray, whatever its eye; a light whose band overflows gets one.
#[test]
fn eye_table_without_triangles_matches_nothing() {
    let t = EyeTable::default();
    assert!(!t.matches(Vec3::ZERO, Vec3::X, 1.0) && !t.matches(t.eye, Vec3::X, f32::INFINITY));
    let t = EyeTable::new([&[], &[], &[]], &[], Vec3::ONE);
    assert!(!t.matches(Vec3::ONE, Vec3::X, f32::INFINITY));
    let t = EyeTable::toward([&[], &[], &[]], &[], Vec3::ONE);
    assert!(!t.matches(Vec3::ZERO, Vec3::ONE, 1.0));
    // A light or a vertex so far out that the band overflows: no table, no panic.
    let big = [&[-3e38f32][..], &[0.0][..], &[0.0][..]];
    let t = EyeTable::toward(big, &[1.0], Vec3::new(3e38, 0.0, 0.0));
    assert!(t.k.is_empty() && !t.matches(Vec3::new(-3e38, 0.0, 0.0), Vec3::X, 3e38));
}

#[test]
fn sphere_never_rejects_a_hit_and_is_tighter_than_distance() {
    let cs = cases(200_000, 4);
    let (mut hits, mut sphere_passes, mut distance_passes) = (0, 0, 0);
    for c in &cs {
        let (centres, radii) = bounding_spheres(&c.v, &[[0, 1, 2]]);
        let dd = c.dir.length_squared();
        let pass = sphere_pass(c.origin, c.dir, dd, dd.sqrt(), centres[0], radii[0]);
        let r2 = reach_sq(&c.v, &[[0, 1, 2]])[0];
        sphere_passes += pass as usize;
        distance_passes += distance_pass(c.origin, c.dir, dd, c.v[0], r2) as usize;
        if full_hit(c) {
            hits += 1;
            assert!(pass, "sphere rejected a hit: origin {} dir {} tri {:?}", c.origin, c.dir, c.v);
        }
    }
    assert!(hits > 40_000);
    assert!(sphere_passes < distance_passes, "sphere {sphere_passes} vs distance {distance_passes}");
}

#[test]
fn bounding_spheres_contain_their_triangles_tightly() {
    let mut rng = SplitMix64::new(5);
    for _ in 0..10_000 {
        let v = [rng.unit_vec3() * 3.0, rng.unit_vec3() * 3.0, rng.unit_vec3() * 3.0];
        let (c, r) = bounding_spheres(&v, &[[0, 1, 2]]);
        let longest = (v[1] - v[0]).length().max((v[2] - v[1]).length()).max((v[0] - v[2]).length());
        for p in v {
            assert!((p - c[0]).length() <= r[0]);
        }
        // Never larger than the circumscribing ball of the longest side (x 1/sqrt(3) for an
        // equilateral triangle, x 1/2 for an obtuse one), with the margin.
        assert!(r[0] <= longest * 0.5774 * 1.0011, "{} vs {longest}", r[0]);
        assert!(r[0] >= longest * 0.5 * 0.9999);
    }
}

#[test]
fn angle_forms_agree_except_at_the_threshold() {
    let cs = cases(100_000, 2);
    for angle_deg in [5.0f32, 30.0, 45.0, 60.0, 90.0, 120.0, 179.0, 180.0] {
        let k = angle_deg.to_radians().cos();
        let mut disagreements_off_threshold = 0;
        let mut passes = 0;
        for c in &cs {
            let a = angle_acos_pass(c.origin, c.dir, c.v[0], angle_deg);
            let b = angle_cos_pass(c.origin, c.dir, c.v[0], k, k * k * c.dir.length_squared());
            passes += a as usize;
            if a != b {
                let to = c.v[0] - c.origin;
                let true_angle =
                    (c.dir.dot(to) as f64 / (c.dir.length() as f64 * to.length() as f64)).acos().to_degrees();
                if (true_angle - angle_deg as f64).abs() > 1e-2 {
                    disagreements_off_threshold += 1;
                }
            }
        }
        assert_eq!(disagreements_off_threshold, 0, "forms disagree at {angle_deg} deg");
        assert!(passes > 0, "nothing passes at {angle_deg} deg");
        if angle_deg == 180.0 {
            assert_eq!(passes, cs.len(), "180 degrees must pass every triangle");
        }
    }
}

#[test]
fn angle_30_loses_hits_and_is_not_conservative() {
    let cs = cases(100_000, 3);
    let lost = cs.iter().filter(|c| full_hit(c) && !angle_acos_pass(c.origin, c.dir, c.v[0], 30.0)).count();
    assert!(lost > 100, "angle 30 should reject some triangles that the full test hits; lost {lost}");
}

#[test]
fn predicate_edge_cases() {
    let o = Vec3::ZERO;
    // A ray starting exactly on the vertex: both angle forms and distance pass.
    assert!(angle_acos_pass(o, Vec3::X, o, 1.0));
    assert!(angle_cos_pass(o, Vec3::X, o, 1f32.to_radians().cos(), 1f32.to_radians().cos().powi(2)));
    assert!(distance_pass(o, Vec3::X, 1.0, o, 0.0));
    // A vertex straight behind: angle 180 passes, 90 does not.
    let k90 = 90f32.to_radians().cos();
    assert!(!angle_acos_pass(o, Vec3::X, -Vec3::X, 90.0));
    assert!(!angle_cos_pass(o, Vec3::X, -Vec3::X, k90, k90 * k90));
    assert!(angle_acos_pass(o, Vec3::X, -Vec3::X, 180.0));
    // Distance: a vertex 2 away from the line passes with reach 2.1, fails with reach 1.9.
    let v = Vec3::new(5.0, 2.0, 0.0);
    assert!(distance_pass(o, Vec3::X, 1.0, v, 2.1 * 2.1));
    assert!(!distance_pass(o, Vec3::X, 1.0, v, 1.9 * 1.9));
    // Distance to the *line*: a vertex behind the origin but near the line passes.
    assert!(distance_pass(o, Vec3::X, 1.0, Vec3::new(-5.0, 0.5, 0.0), 1.0));
}

#[test]
fn acos_polynomial_is_accurate_and_exact_at_the_ends() {
    use tracer::cull::acos;
    assert_eq!(acos(1.0), 0.0);
    assert_eq!(acos(-1.0), std::f32::consts::PI);
    assert_eq!(acos(-1.0).to_degrees(), 180.0);
    assert!((acos(0.0) - std::f32::consts::FRAC_PI_2).abs() <= 2.5e-7);
    let mut worst = 0f64;
    let n = 2_000_001;
    for k in 0..n {
        let x = -1.0 + 2.0 * k as f32 / (n - 1) as f32;
        let err = (acos(x) as f64 - (x as f64).acos()).abs();
        worst = worst.max(err);
        assert!(acos(x) >= 0.0 && acos(x) <= std::f32::consts::PI);
    }
    assert!(worst <= 5e-7, "worst error {worst:e} rad");
    // Monotone: a larger cosine never gives a larger angle (the threshold test relies on it).
    let mut prev = acos(-1.0);
    for k in 1..n {
        let x = -1.0 + 2.0 * k as f32 / (n - 1) as f32;
        assert!(acos(x) <= prev, "acos not monotone at {x}");
        prev = acos(x);
    }
}
