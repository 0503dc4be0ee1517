//! Deterministic procedural meshes: the seven stand-ins for the paper's meshes (committed under
//! meshes/) and closed scaling meshes of any triangle count (`generated:sphere:N`, never committed).
//!
//! Each stand-in is built from parametric parts (closed two-pole surfaces, one-pole cups, open
//! grids and tubes) whose resolutions were chosen so that the triangle count equals the paper's
//! exactly and `neighbors_avg = 3 T / V` lands within 0.1 of the paper's (open pieces and seams
//! with duplicated vertices add vertices, as in the paper's own meshes); the whole mesh is then
//! scaled uniformly so that `longest_side_avg` equals the paper's. Everything is f32 arithmetic in
//! a fixed order and the OBJ writer uses fixed formatting, so regenerating gives the same bytes.

use glam::Vec3;
use std::collections::HashMap;
use std::f32::consts::{PI, TAU};
use tracer::Mesh;

/// One stand-in: its file name, the paper's figures it imitates, what it looks like.
pub struct StandIn {
    pub file: &'static str,
    pub paper_name: &'static str,
    pub triangles: usize,
    pub neighbors_avg: f64,
    pub longest_side_avg: f64,
    pub looks_like: &'static str,
    pub build: fn() -> Builder,
}

pub const STAND_INS: [StandIn; 7] = [
    StandIn {
        file: "mesh-1344.obj",
        paper_name: "1344 triangles (Table 1)",
        triangles: 1344,
        neighbors_avg: 5.9822,
        longest_side_avg: 48.5245,
        looks_like: "a closed smooth solid: a three-lobed pebble",
        build: pebble,
    },
    StandIn {
        file: "sunflower.obj",
        paper_name: "SunFlower",
        triangles: 3966,
        neighbors_avg: 3.48813,
        longest_side_avg: 27.5898,
        looks_like: "a sunflower: seed disc, two rings of separate petals, stem, two leaves",
        build: sunflower,
    },
    StandIn {
        file: "mesh-11002.obj",
        paper_name: "11002 triangles (Table 1)",
        triangles: 11002,
        neighbors_avg: 5.7322,
        longest_side_avg: 38.6012,
        looks_like: "a closed detailed solid: a ball studded with round knobs",
        build: studded_ball,
    },
    StandIn {
        file: "dolphin.obj",
        paper_name: "Dolphin",
        triangles: 1692,
        neighbors_avg: 5.93684,
        longest_side_avg: 34.0231,
        looks_like: "a dolphin: body with beak, dorsal fin, two flippers, tail flukes",
        build: dolphin,
    },
    StandIn {
        file: "apel.obj",
        paper_name: "Apel",
        triangles: 1704,
        neighbors_avg: 5.89619,
        longest_side_avg: 24.8147,
        looks_like: "an apple with a stem and a leaf",
        build: apple,
    },
    StandIn {
        file: "r_falke.obj",
        paper_name: "R_Falke",
        triangles: 3574,
        neighbors_avg: 5.75215,
        longest_side_avg: 54.1973,
        looks_like: "an aircraft: fuselage, wings, tailplane, fin, two engine nacelles",
        build: aircraft,
    },
    StandIn {
        file: "teapot.obj",
        paper_name: "Teapot",
        triangles: 3751,
        neighbors_avg: 5.69484,
        longest_side_avg: 0.22526,
        looks_like: "a teapot: body, lid with knob, spout, handle",
        build: teapot,
    },
];

/// Accumulates parts; `finish` computes smooth normals and scales the result.
#[derive(Default)]
pub struct Builder {
    pos: Vec<Vec3>,
    idx: Vec<[u32; 3]>,
    parts: Vec<usize>,
}

impl Builder {
    fn start_part(&mut self) -> u32 {
        self.parts.push(self.pos.len());
        self.pos.len() as u32
    }

    /// A closed surface with a pole at `v = 0` and one at `v = 1`; `f(u, v)` with `u` in [0, 1)
    /// around. `2 l (s - 1)` triangles; `l (s - 1) + 2` vertices, plus `s - 1` with `seam` (the
    /// `u = 0` column written again at `u = 1`, as many exporters do).
    pub fn closed(&mut self, l: u32, s: u32, seam: bool, f: impl Fn(f32, f32) -> Vec3) {
        let base = self.start_part();
        let cols = if seam { l + 1 } else { l };
        self.pos.push(f(0.0, 0.0));
        for i in 1..s {
            for j in 0..cols {
                self.pos.push(f(j as f32 / l as f32, i as f32 / s as f32));
            }
        }
        self.pos.push(f(0.0, 1.0));
        let south = self.pos.len() as u32 - 1;
        let ring = |i: u32, j: u32| base + 1 + (i - 1) * cols + if seam { j } else { j % l };
        for j in 0..l {
            self.idx.push([base, ring(1, j + 1), ring(1, j)]);
        }
        for i in 1..s - 1 {
            for j in 0..l {
                let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
                self.idx.push([a, b, c]);
                self.idx.push([a, c, d]);
            }
        }
        for j in 0..l {
            self.idx.push([south, ring(s - 1, j), ring(s - 1, j + 1)]);
        }
    }

    /// A surface with a pole at `v = 0` and an open rim at `v = 1` (a bowl, a lid):
    /// `l + 2 l (s - 1)` triangles, `1 + l s` vertices (plus `s` with `seam`).
    pub fn cup(&mut self, l: u32, s: u32, seam: bool, f: impl Fn(f32, f32) -> Vec3) {
        let base = self.start_part();
        let cols = if seam { l + 1 } else { l };
        self.pos.push(f(0.0, 0.0));
        for i in 1..=s {
            for j in 0..cols {
                self.pos.push(f(j as f32 / l as f32, i as f32 / s as f32));
            }
        }
        let ring = |i: u32, j: u32| base + 1 + (i - 1) * cols + if seam { j } else { j % l };
        for j in 0..l {
            self.idx.push([base, ring(1, j + 1), ring(1, j)]);
        }
        for i in 1..s {
            for j in 0..l {
                let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
                self.idx.push([a, b, c]);
                self.idx.push([a, c, d]);
            }
        }
    }

    /// An open grid of `l x s` quads, `u` across and `v` along, both in [0, 1]: `2 l s` triangles,
    /// `(l + 1)(s + 1)` vertices. With `wrap` the `u = 1` column is the `u = 0` column (a tube
    /// open at both ends): `l (s + 1)` vertices.
    pub fn grid(&mut self, l: u32, s: u32, wrap: bool, f: impl Fn(f32, f32) -> Vec3) {
        let base = self.start_part();
        let cols = if wrap { l } else { l + 1 };
        for i in 0..=s {
            for j in 0..cols {
                self.pos.push(f(j as f32 / l as f32, i as f32 / s as f32));
            }
        }
        let at = |i: u32, j: u32| base + i * cols + if wrap { j % l } else { j };
        for i in 0..s {
            for j in 0..l {
                let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
                self.idx.push([a, b, c]);
                self.idx.push([a, c, d]);
            }
        }
    }

    /// Smooth normals (area-weighted face normals, averaged over vertices of one part that share
    /// a position, so seams and poles shade smoothly), then a uniform scale about the origin that
    /// makes the mean longest side `longest_side_avg` (when given).
    pub fn finish(mut self, name: &str, longest_side_avg: Option<f64>) -> Mesh {
        if let Some(target) = longest_side_avg {
            let mut sum = 0.0f64;
            for t in &self.idx {
                let (a, b, c) = (self.pos[t[0] as usize], self.pos[t[1] as usize], self.pos[t[2] as usize]);
                sum += (b - a).length().max((c - b).length()).max((a - c).length()) as f64;
            }
            let scale = (target / (sum / self.idx.len() as f64)) as f32;
            for p in &mut self.pos {
                *p *= scale;
            }
        }
        let mut acc = vec![Vec3::ZERO; self.pos.len()];
        for t in &self.idx {
            let (a, b, c) = (self.pos[t[0] as usize], self.pos[t[1] as usize], self.pos[t[2] as usize]);
            let n = (b - a).cross(c - a);
            for &i in t {
                acc[i as usize] += n;
            }
        }
        let mut bounds = self.parts.clone();
        bounds.push(self.pos.len());
        let mut normals = acc.clone();
        for w in bounds.windows(2) {
            let mut by_pos: HashMap<[u32; 3], Vec3> = HashMap::new();
            #[allow(clippy::needless_range_loop)]
            for i in w[0]..w[1] {
                *by_pos.entry(self.pos[i].to_array().map(f32::to_bits)).or_default() += acc[i];
            }
            #[allow(clippy::needless_range_loop)]
            for i in w[0]..w[1] {
                normals[i] = by_pos[&self.pos[i].to_array().map(f32::to_bits)];
            }
        }
        let normals = normals.into_iter().map(|n| n.try_normalize().unwrap_or(Vec3::Y)).collect();
        Mesh::from_parts(name, self.pos, Some(normals), self.idx).expect("generated meshes are valid")
    }
}

/// Unit-sphere point for `u` around the y axis and `v` from the north pole (v = 0) to the south.
fn sph(u: f32, v: f32) -> Vec3 {
    let (th, ph) = (PI * v, TAU * u);
    Vec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin())
}

/// Unit-sphere point with the poles on the x axis (v = 0 at -x), for bodies lying along x.
fn sph_x(u: f32, v: f32) -> Vec3 {
    let (th, ph) = (PI * v, TAU * u);
    Vec3::new(-th.cos(), th.sin() * ph.cos(), th.sin() * ph.sin())
}

/// `x^e` for `x >= 0`, 0 below (sin(pi) rounds to a tiny negative number).
fn spow(x: f32, e: f32) -> f32 {
    x.max(0.0).powf(e)
}

fn smooth(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

#[allow(clippy::too_many_arguments)]
/// An ellipsoid-like closed part: the unit sphere scaled by `r` along local axes `ax` (x), `ay`,
/// `az`, centred at `c`, optionally swept along `ax` by `sweep * y`.
fn blob(b: &mut Builder, l: u32, s: u32, c: Vec3, ax: Vec3, ay: Vec3, az: Vec3, sweep: f32) {
    b.closed(l, s, false, |u, v| {
        let p = sph_x(u, v);
        c + ax * (p.x + sweep * (p.y * 0.5 + 0.5)) + ay * p.y + az * p.z
    });
}

fn pebble() -> Builder {
    let mut b = Builder::default();
    b.closed(32, 22, false, |u, v| {
        let p = sph(u, v);
        let lobes = 1.0 + 0.22 * (3.0 * TAU * u).cos() * (PI * v).sin().powi(2);
        Vec3::new(p.x * lobes, 1.15 * p.y + 0.08 * (2.0 * PI * v).sin(), p.z * lobes)
    });
    b
}

fn dolphin() -> Builder {
    let mut b = Builder::default();
    // Body along x from the beak (x = -1.2) to the tail stock (x = 1.2), arched, with a melon.
    b.closed(24, 27, false, |u, v| {
        let p = sph_x(u, v);
        let x = 1.2 * (-(PI * v).cos());
        let t = v;
        let girth = 0.26 * spow((PI * t.powf(0.75)).sin(), 0.8) * (1.0 - 0.55 * smooth((t - 0.55) / 0.45));
        let beak = 1.0 - 0.55 * (1.0 - smooth(t / 0.16));
        let r = girth * beak + 0.012;
        let arch = 0.12 * (PI * t).sin() - 0.10 * smooth((t - 0.6) / 0.4);
        let melon = 0.05 * (-(t - 0.18).powi(2) / 0.004).exp();
        Vec3::new(x, arch + 1.05 * r * p.y + melon * p.y.max(0.0), 0.85 * r * p.z)
    });
    // Dorsal fin, swept back; two flippers; horizontal flukes.
    blob(
        &mut b,
        9,
        7,
        Vec3::new(0.15, 0.48, 0.0),
        Vec3::new(0.14, 0.0, 0.0),
        Vec3::new(0.0, 0.16, 0.0),
        Vec3::new(0.0, 0.0, 0.025),
        0.25,
    );
    for side in [-1.0f32, 1.0] {
        blob(
            &mut b,
            6,
            7,
            Vec3::new(-0.45, -0.12, 0.28 * side),
            Vec3::new(0.1, -0.03, 0.0),
            Vec3::new(0.0, 0.02, 0.0),
            Vec3::new(0.0, -0.05, 0.14 * side),
            0.2,
        );
    }
    b.closed(12, 9, false, |u, v| {
        let p = sph_x(u, v);
        // Flukes: wide in z, thin in y, swept back at the tips.
        let z = 0.42 * p.z;
        Vec3::new(1.27 + 0.13 * p.x + 0.35 * z * z / 0.42, 0.02 + 0.025 * p.y, z)
    });
    b
}

fn apple() -> Builder {
    let mut b = Builder::default();
    b.closed(28, 29, false, |u, v| {
        let p = sph(u, v);
        let th = PI * v;
        let r = 1.0 + 0.08 * (th - 0.9).sin() - 0.1 * (1.0 - th / PI);
        let y = p.y - 0.38 * (-(th / 0.42).powi(2)).exp() + 0.22 * (-((PI - th) / 0.45).powi(2)).exp();
        Vec3::new(r * p.x, 0.92 * y, r * p.z)
    });
    // Stem: an open tube from inside the dimple, curving out.
    b.grid(6, 4, true, |u, v| {
        let ph = TAU * u;
        let c = Vec3::new(0.12 * v * v, 0.5 + 0.55 * v, 0.0);
        c + 0.035 * Vec3::new(ph.cos(), 0.0, ph.sin())
    });
    // Leaf: an open curved sheet from the stem.
    b.grid(4, 11, false, |u, v| {
        let w = 0.22 * spow((PI * v).sin(), 0.8) * (2.0 * u - 1.0);
        let along = 0.65 * v;
        Vec3::new(
            0.08 + along * 0.9,
            0.93 + 0.25 * along - 0.35 * along * along + 0.06 * (2.0 * u - 1.0).powi(2),
            w + 0.15 * along,
        )
    });
    b
}

fn aircraft() -> Builder {
    let mut b = Builder::default();
    // Fuselage along x, nose at -x, with a seam (duplicated first column) as exporters write it.
    b.closed(24, 37, true, |u, v| {
        let p = sph_x(u, v);
        let x = 2.0 * (-(PI * v).cos());
        let r = 0.22 * spow((PI * v.powf(0.7)).sin(), 0.5) * (1.0 - 0.6 * smooth((v - 0.6) / 0.4)) + 0.01;
        let lift = 0.12 * smooth((v - 0.6) / 0.4);
        Vec3::new(x, lift + r * p.y, r * p.z)
    });
    // Wings, tailplane halves and fin: closed flattened parts with swept, tapered planforms.
    let wing =
        |b: &mut Builder, l: u32, s: u32, root: Vec3, span: Vec3, chord: f32, taper: f32, sweep: f32, thick: f32| {
            b.closed(l, s, false, |u, v| {
                let ph = TAU * u;
                let (cx, cy) = (0.5 * chord * ph.cos(), 0.5 * thick * ph.sin());
                let t = v;
                let k = 1.0 - (1.0 - taper) * t;
                let e = spow((PI * v).sin(), 0.15);
                let span_dir = span.normalize();
                let up = if span_dir.y.abs() > 0.9 { Vec3::Z } else { Vec3::Y };
                root + span * t + Vec3::X * (sweep * t + cx * k * e) + up * cy * k * e
            });
        };
    for side in [-1.0f32, 1.0] {
        wing(&mut b, 16, 20, Vec3::new(-0.2, -0.05, 0.0), Vec3::new(0.25, 0.08, 2.1 * side), 0.9, 0.4, 0.4, 0.12);
        wing(&mut b, 8, 10, Vec3::new(1.55, 0.14, 0.0), Vec3::new(0.1, 0.02, 0.75 * side), 0.45, 0.5, 0.2, 0.06);
    }
    wing(&mut b, 15, 6, Vec3::new(1.45, 0.12, 0.0), Vec3::new(0.3, 0.75, 0.0), 0.55, 0.45, 0.25, 0.06);
    // Engine nacelles: open tubes under the wings.
    for side in [-1.0f32, 1.0] {
        b.grid(12, 4, true, |u, v| {
            let ph = TAU * u;
            let r = 0.11 * (1.0 - 0.25 * v);
            Vec3::new(-0.55 + 0.7 * v, -0.2 + r * ph.sin(), 0.8 * side + r * ph.cos())
        });
    }
    b
}

fn teapot() -> Builder {
    let mut b = Builder::default();
    // Body of revolution from the bottom centre to the open rim.
    let profile = |t: f32| -> (f32, f32) {
        // (radius, height) along the body's silhouette, bottom centre to rim.
        let pts = [(0.0, 0.0), (0.72, 0.0), (0.95, 0.25), (1.02, 0.55), (0.92, 0.92), (0.72, 1.1), (0.62, 1.15)];
        let x = t * (pts.len() - 1) as f32;
        let i = (x.floor() as usize).min(pts.len() - 2);
        let f = smooth(x - i as f32);
        let (a, c) = (pts[i], pts[i + 1]);
        (a.0 + (c.0 - a.0) * f, a.1 + (c.1 - a.1) * f)
    };
    b.cup(35, 30, true, |u, v| {
        let (r, y) = profile(v);
        let ph = TAU * u;
        Vec3::new(r * ph.cos(), y, r * ph.sin())
    });
    // Lid: a cup from the knob's top down to the rim.
    b.cup(36, 10, true, |u, v| {
        let ph = TAU * u;
        let (r, y) = if v < 0.35 {
            let t = v / 0.35;
            (0.13 * (PI * t).sin() + 0.02 * t, 1.42 - 0.16 * t)
        } else {
            let t = (v - 0.35) / 0.65;
            (0.04 + 0.62 * t, 1.26 - 0.12 * t * t)
        };
        Vec3::new(r * ph.cos(), y, r * ph.sin())
    });
    // Spout: an open, tapering, curved tube from the body to the tip.
    b.grid(12, 17, true, |u, v| {
        let c = Vec3::new(0.8 + 0.75 * v, 0.35 + 0.75 * v * v, 0.0);
        let tangent = Vec3::new(0.75, 1.5 * v, 0.0).normalize();
        let side = Vec3::Z;
        let normal = side.cross(tangent);
        let r = 0.2 - 0.11 * v;
        let ph = TAU * u;
        c + r * (ph.cos() * normal + ph.sin() * side)
    });
    // Handle: an open tube along a C-shaped curve, both ends inside the body.
    b.grid(9, 33, true, |u, v| {
        let a = PI * (0.5 + v);
        let c = Vec3::new(-0.88 + 0.45 * a.cos(), 0.62 + 0.36 * a.sin(), 0.0);
        let tangent = Vec3::new(-a.sin(), a.cos(), 0.0);
        let normal = Vec3::Z.cross(tangent);
        let ph = TAU * u;
        c + 0.07 * (ph.cos() * normal + ph.sin() * 1.4 * Vec3::Z)
    });
    b
}

fn sunflower() -> Builder {
    let mut b = Builder::default();
    // The flower head faces +z (towards the camera), tilted up a little, at height 2.
    let head = Vec3::new(0.0, 2.0, 0.0);
    let tilt = |p: Vec3| -> Vec3 {
        let (s, c) = (0.25f32.sin(), 0.25f32.cos());
        Vec3::new(p.x, c * p.y + s * p.z, -s * p.y + c * p.z) + head
    };
    // Seed disc: a flattened closed part, bulging towards the viewer.
    b.closed(20, 12, false, |u, v| {
        let p = sph(u, v);
        tilt(Vec3::new(0.5 * p.x, 0.5 * p.z, 0.12 * p.y))
    });
    // Florets: 225 small open four-sided pyramids on a Fibonacci spiral over the disc.
    let florets = 225;
    for k in 0..florets {
        let r = 0.46 * ((k as f32 + 0.5) / florets as f32).sqrt();
        let a = k as f32 * PI * (3.0 - 5f32.sqrt());
        let c = Vec3::new(r * a.cos(), r * a.sin(), 0.12 * (1.0 - (r / 0.5).powi(2)).max(0.0).sqrt());
        let h = 0.025;
        b.cup(4, 1, false, |u, v| {
            if v == 0.0 {
                return tilt(c + Vec3::new(0.0, 0.0, h));
            }
            let ph = TAU * u + a;
            tilt(c + 0.022 * Vec3::new(ph.cos(), ph.sin(), 0.0))
        });
    }
    // Petals: separate open strips (2 quads wide, 7 long), three rings of 24.
    for (ring, len, z) in [(0u32, 0.8f32, 0.0f32), (1, 0.7, 0.025), (2, 0.6, 0.05)] {
        let count = 24;
        for k in 0..count {
            let ang = TAU * (k as f32 + ring as f32 / 3.0) / count as f32;
            let (dir, side) = (Vec3::new(ang.cos(), ang.sin(), 0.0), Vec3::new(-ang.sin(), ang.cos(), 0.0));
            b.grid(2, 7, false, |u, v| {
                let w = 0.1 * spow((PI * v.powf(0.8)).sin(), 1.0) * (2.0 * u - 1.0);
                let r = 0.45 + len * v;
                let cup = -0.12 * v * v + 0.03 * (2.0 * u - 1.0).powi(2) + z;
                tilt(dir * r + side * w + Vec3::Z * cup)
            });
        }
    }
    // Stem: an open tube down to the ground.
    b.grid(7, 23, true, |u, v| {
        let ph = TAU * u;
        let c = Vec3::new(0.08 * (PI * v).sin(), 2.0 - 2.0 * v, -0.2);
        c + 0.06 * Vec3::new(ph.cos(), 0.0, ph.sin())
    });
    // Leaves: open sheets from the stem.
    for (side, h) in [(-1.0f32, 0.8f32), (1.0, 1.2)] {
        b.grid(6, 12, false, |u, v| {
            let w = 0.2 * (PI * v).sin() * (2.0 * u - 1.0);
            let along = 0.8 * v;
            Vec3::new(side * along, h + 0.3 * along - 0.45 * along * along, -0.2 + w + 0.08 * (2.0 * u - 1.0).powi(2))
        });
    }
    b
}

fn studded_ball() -> Builder {
    let mut b = Builder::default();
    // The ball, with a seam.
    b.closed(57, 54, true, sph);
    // Knobs on a Fibonacci spiral, each a closed part half sunk into the ball; every fourth is
    // written with a seam.
    let n = 62;
    for k in 0..n {
        let y = 1.0 - 2.0 * (k as f32 + 0.5) / n as f32;
        let r = (1.0 - y * y).sqrt();
        let a = k as f32 * PI * (3.0 - 5f32.sqrt());
        let d = Vec3::new(r * a.cos(), y, r * a.sin());
        let (t1, t2) = {
            let t1 = d.any_orthonormal_vector();
            (t1, d.cross(t1))
        };
        b.closed(8, 6, k % 4 == 0, |u, v| {
            let p = sph(u, v);
            d * (1.0 + 0.1 * p.y) + 0.13 * (t1 * p.x + t2 * p.z)
        });
    }
    b
}

/// A closed sphere of radius 1 with exactly `n` triangles (100 to 2,000,000): the UV sphere with
/// the most triangles not above `n` (slices about twice the stacks), then triangles split at a new
/// vertex on the sphere (each split adds 2 triangles and keeps the mesh closed). A closed 2-manifold
/// always has an even number of triangles, so for odd `n` one triangle is split in two at an edge
/// midpoint instead: a T-junction with its neighbour, geometrically still closed.
/// Triangle counts `generated:sphere:N` accepts.
pub const SPHERE_MIN: usize = 100;
pub const SPHERE_MAX: usize = 2_000_000;

pub fn sphere(n: usize) -> Result<Mesh, String> {
    if !(SPHERE_MIN..=SPHERE_MAX).contains(&n) {
        return Err(format!("generated:sphere:{n}: the triangle count must be in [{SPHERE_MIN}, {SPHERE_MAX}]"));
    }
    // T = 2 l (s - 1) with l ~ 2 (s - 1).
    let m = ((n as f64 / 4.0).sqrt().floor() as u32).max(3);
    let (mut best, mut best_t) = ((0u32, 0u32), 0usize);
    for s1 in m.saturating_sub(3).max(2)..=m + 3 {
        let l = (n / (2 * s1 as usize)) as u32;
        let t = 2 * l as usize * s1 as usize;
        if l >= 3 && t <= n && t > best_t {
            best = (l, s1 + 1);
            best_t = t;
        }
    }
    let (l, s) = best;
    let base = tracer::procedural::uv_sphere(Vec3::ZERO, 1.0, l, s);
    let mut pos = base.positions;
    let mut idx = base.indices;
    let extra = n - idx.len();
    // Split the first `extra / 2` triangles of the middle band, spread evenly over the list.
    let splits = extra / 2;
    let stride = (idx.len() / (splits + 1)).max(1);
    for k in 0..splits {
        let i = k * stride;
        let [a, b2, c] = idx[i];
        let centre = (pos[a as usize] + pos[b2 as usize] + pos[c as usize]).normalize();
        let v = pos.len() as u32;
        pos.push(centre);
        idx[i] = [a, b2, v];
        idx.push([b2, c, v]);
        idx.push([c, a, v]);
    }
    if extra % 2 == 1 {
        // T-junction split of the last triangle along its first edge.
        let last = idx.len() - 1;
        let [a, b2, c] = idx[last];
        let mid = 0.5 * (pos[a as usize] + pos[b2 as usize]);
        let v = pos.len() as u32;
        pos.push(mid);
        idx[last] = [a, v, c];
        idx.push([v, b2, c]);
    }
    let normals = pos.iter().map(|p| p.normalize()).collect();
    Mesh::from_parts(format!("generated:sphere:{n}"), pos, Some(normals), idx).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Number of edges used by other than exactly two triangles (0 for a closed 2-manifold).
    fn open_edges(m: &Mesh) -> usize {
        let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &m.indices {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        uses.values().filter(|&&n| n != 2).count()
    }

    #[test]
    fn generated_spheres_have_the_requested_count_and_are_closed() {
        for n in [100usize, 101, 102, 1692, 3966, 11002, 12345, 99_999, 250_000] {
            let m = sphere(n).unwrap();
            assert_eq!(m.triangle_count(), n);
            if n % 2 == 0 {
                assert_eq!(open_edges(&m), 0, "sphere {n} is not closed");
            } else {
                // The T-junction: the split edge's two halves and the neighbour's full edge.
                assert_eq!(open_edges(&m), 3, "sphere {n}");
            }
            // Every vertex is on the sphere but the T-junction's edge midpoint (odd counts).
            let off = m.positions.iter().filter(|p| (p.length() - 1.0).abs() > 1e-5).count();
            assert_eq!(off, n % 2, "sphere {n}");
        }
        assert!(sphere(99).is_err() && sphere(2_000_001).is_err());
    }

    #[test]
    fn largest_generated_sphere() {
        let m = sphere(2_000_000).unwrap();
        assert_eq!(m.triangle_count(), 2_000_000);
    }

    #[test]
    fn closed_parts_are_closed() {
        for si in STAND_INS.iter().filter(|s| s.file == "mesh-1344.obj" || s.file == "dolphin.obj") {
            let m = (si.build)().finish(si.file, None);
            assert_eq!(open_edges(&m), 0, "{}", si.file);
        }
    }
}
