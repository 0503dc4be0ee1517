//! The Whitted shading path and the frame loop.
//!
//! One file holds the whole shading path: closest hit, ambient + diffuse + Phong specular per lamp
//! with a hard shadow ray, mirror reflection, refraction with total internal reflection, recursion
//! up to `scene.max_depth` (at most [`MAX_DEPTH`]), and at most [`MAX_SECONDARY_RAYS`]
//! reflection and refraction rays per primary ray. Every ray kind goes through the same scene
//! queries, and so through the same mesh kernel. Counting renders recurse here; timed renders
//! trace each row breadth first with the same helpers (`render/wavefront.rs`), so that every ray
//! kind meets the mesh in blocks, and draw the same picture.
//!
//! The frame is rendered in parallel over rows with rayon; each pixel depends only on its own rays,
//! and counters are summed per row in row order, so images and counters are identical for any
//! thread count. The culling mode is matched once per render ([`Renderer::render`], through
//! [`PreparedMesh::with_accel`]) into a kernel monomorphised for its predicate; counting is a type
//! parameter too, off in timed renders.

use crate::brute::{MeshAccel, TriHit};
use crate::camera::CameraBasis;
use crate::counters::{Counters, NoStats, Stats};
use crate::material::{Light, Material};
use crate::mesh::Mesh;
use crate::prepared::{AccelVisitor, PreparedMesh, Viewpoints};
use crate::ray::{Hit, NO_HIT_ID, ObjectId, Ray, RayKind};
use crate::scene::{MAX_DEPTH, Scene};
use crate::shapes::{intersect_plane, intersect_sphere};
use glam::Vec3;
use rayon::prelude::*;

mod wavefront;

/// The most reflection and refraction rays one primary ray may spawn, all depths together; once
/// they are spent, a surface adds no further reflected or refracted light. The full tree at depth
/// `d` has `2^(d+1) - 2` such rays (each hit spawns a reflection and a refraction ray), 62 at the
/// default depth 5 and 2,046 at depth 10, so the budget never binds at depth 10 or less (the
/// committed experiments use 0 and 5) and the images there are unchanged; it bounds the work of
/// a deep glass scene (depth 64: 2^65 rays unbounded) to 2,048 rays and their shadow rays.
pub const MAX_SECONDARY_RAYS: u32 = 2048;

/// A rendered image with its primary-ray ID buffer and, from a counting render, the counters and a
/// per-pixel count of full triangle tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// RGB8, row-major, top row first.
    pub rgb: Vec<u8>,
    /// What each primary ray hit ([`ObjectId::to_id`], or [`NO_HIT_ID`]).
    pub primary_ids: Vec<u32>,
    pub counters: Option<Counters>,
    /// Full triangle tests spent on each pixel (all its rays), from a counting render.
    pub triangle_tests_per_pixel: Option<Vec<u32>>,
}

/// Owns the thread pool; rendering happens inside it.
pub struct Renderer {
    pool: rayon::ThreadPool,
}

impl Renderer {
    /// `threads = 0` uses every core.
    pub fn new(threads: usize) -> Result<Renderer, rayon::ThreadPoolBuildError> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        Ok(Renderer { pool })
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Runs `f` in the renderer's thread pool: what `f` parallelises with rayon (the BVH build in
    /// [`PreparedMesh`]'s preparation) then uses the renderer's threads, and no second pool
    /// competes with them for the cores.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// Renders `scene` with `mesh` under the prepared mode. With `count`, the render also returns
    /// exact counters (a counting render is slower; time renders with `count = false`).
    pub fn render(&self, scene: &Scene, mesh: &Mesh, prep: &PreparedMesh, count: bool) -> Frame {
        if !count {
            let mut frame = Frame::default();
            self.render_into(scene, mesh, prep, &mut frame);
            return frame;
        }
        struct Counted<'a> {
            renderer: &'a Renderer,
            scene: &'a Scene,
            mesh: &'a Mesh,
        }
        impl AccelVisitor for Counted<'_> {
            type Output = Frame;
            fn visit<A: MeshAccel>(self, accel: &A) -> Frame {
                self.renderer.frame_counted(&Tracer { world: World { scene: self.scene, mesh: self.mesh }, accel })
            }
        }
        prep.with_accel_at(mesh, &viewpoints(scene), Counted { renderer: self, scene, mesh })
    }

    /// A timed render (no counters) into `frame`, whose buffers are reused: the image `render`
    /// gives with `count = false`, whatever `frame` held before (another size, counters). The
    /// runner times renders this way, so that a fresh image's allocation and first-touch page
    /// faults (a 640x480 frame is 1.2 MB of RGB and IDs) are not inside the timing.
    pub fn render_into(&self, scene: &Scene, mesh: &Mesh, prep: &PreparedMesh, frame: &mut Frame) {
        struct Into<'a> {
            renderer: &'a Renderer,
            scene: &'a Scene,
            mesh: &'a Mesh,
            frame: &'a mut Frame,
        }
        impl AccelVisitor for Into<'_> {
            type Output = ();
            fn visit<A: MeshAccel>(self, accel: &A) {
                let tracer = Tracer { world: World { scene: self.scene, mesh: self.mesh }, accel };
                self.renderer.frame_timed(&tracer, self.frame)
            }
        }
        prep.with_accel_at(mesh, &viewpoints(scene), Into { renderer: self, scene, mesh, frame })
    }

    /// A timed render into `frame`: rows written in place, each worker reusing its buffers
    /// (`wavefront.rs`). Every byte and ID of the frame is written.
    fn frame_timed<A: MeshAccel>(&self, tracer: &Tracer<'_, A>, frame: &mut Frame) {
        let cam = tracer.world.scene.camera;
        let (w, h) = (cam.width, cam.height);
        let basis = cam.basis();
        let n = (w * h) as usize;
        frame.width = w;
        frame.height = h;
        frame.rgb.resize(3 * n, 0);
        frame.primary_ids.resize(n, 0);
        frame.counters = None;
        frame.triangle_tests_per_pixel = None;
        self.timed_rows(w as usize, &mut frame.rgb, &mut frame.primary_ids, &|wave, y, rgb, ids| {
            tracer.row_wavefront(wave, &basis, y, rgb, ids)
        });
    }

    /// The parallel loop of a timed render: `row` called once per row, with the worker's buffers
    /// and the row's pixels and IDs. Not generic over the kernel: `row` is a `dyn` call per row
    /// (of `w` pixels), so rayon's machinery is compiled once instead of once per kernel (81 of
    /// them; it was 40 % of the tracer's code, and most of its build time).
    fn timed_rows(&self, w: usize, rgb: &mut [u8], ids: &mut [u32], row: &RowFn<'_>) {
        self.pool.install(|| {
            let rows = rgb.par_chunks_mut(3 * w).zip(ids.par_chunks_mut(w));
            rows.enumerate()
                .for_each_init(wavefront::Wave::default, |wave, (y, (rgb, ids))| row(wave, y as u32, rgb, ids));
        });
    }

    /// A counting render: every ray traced recursively with exact counters, summed per row in row
    /// order.
    fn frame_counted<A: MeshAccel>(&self, tracer: &Tracer<'_, A>) -> Frame {
        let cam = tracer.world.scene.camera;
        let (w, h) = (cam.width, cam.height);
        let basis = cam.basis();
        let rows = self.counted_rows(h, &|y| tracer.row(&basis, y, w));
        counted_frame(w, h, rows)
    }

    /// The parallel loop of a counting render: rows `0..h`, each from `row`, in row order (not
    /// generic over the kernel, as [`Renderer::timed_rows`]).
    fn counted_rows(&self, h: u32, row: &(dyn Fn(u32) -> Row + Sync)) -> Vec<Row> {
        self.pool.install(|| (0..h).into_par_iter().map(row).collect())
    }
}

/// A counting render's frame from its rows, in row order, with the counters summed in that order.
fn counted_frame(w: u32, h: u32, rows: Vec<Row>) -> Frame {
    let n = (w * h) as usize;
    let mut rgb = Vec::with_capacity(3 * n);
    let mut primary_ids = Vec::with_capacity(n);
    let mut per_pixel = Vec::with_capacity(n);
    let mut total = Counters::default();
    for row in rows {
        rgb.extend_from_slice(&row.rgb);
        primary_ids.extend_from_slice(&row.ids);
        per_pixel.extend_from_slice(&row.tests);
        total += row.counters;
    }
    Frame { width: w, height: h, rgb, primary_ids, counters: Some(total), triangle_tests_per_pixel: Some(per_pixel) }
}

/// A timed render's row: worker buffers, row index, the row's RGB8 bytes and primary IDs.
type RowFn<'a> = dyn Fn(&mut wavefront::Wave, u32, &mut [u8], &mut [u32]) + Sync + 'a;

struct Row {
    rgb: Vec<u8>,
    ids: Vec<u32>,
    tests: Vec<u32>,
    counters: Counters,
}

/// Converts a linear colour in [0, 1] to RGB8 (clamped, rounded; no gamma, so the bytes depend
/// only on the shading arithmetic). NaN gives 0.
#[inline]
fn to_rgb8(c: Vec3) -> [u8; 3] {
    [quantise(c.x), quantise(c.y), quantise(c.z)]
}

/// One channel of [`to_rgb8`]: `(x.clamp(0, 1) * 255 + 0.5) as u8` (NaN gives 0), written so
/// that a loop of it runs in vector registers. `max` then `min` (not `clamp`, which keeps a NaN)
/// map NaN to 0 and every other value into [0, 1], so the sum lies in [0.5, 255.5] and the
/// unchecked conversion truncates it as `as u8` would, without the saturating cast's checks.
/// tests/render.rs checks it against `as u8` over the `f32` bit patterns.
#[inline(always)]
#[allow(clippy::manual_clamp)]
pub fn quantise(x: f32) -> u8 {
    let c = x.max(0.0).min(1.0) * 255.0 + 0.5;
    // SAFETY: `c` is in [0.5, 255.5] (not NaN, see above), and truncates into 0..=255.
    unsafe { c.to_int_unchecked::<u8>() }
}

/// Writes `colors` as RGB8 into `rgb` (three bytes per colour), as [`to_rgb8`] does, in one loop
/// over the channels.
#[inline]
fn write_rgb8(colors: &[Vec3], rgb: &mut [u8]) {
    assert_eq!(rgb.len(), 3 * colors.len(), "write_rgb8: three bytes per colour");
    // SAFETY: glam's `Vec3` is `#[repr(C)]` of three `f32`s (size 12, align 4, no padding), so
    // `colors` is `3 * colors.len()` contiguous `f32`s.
    let flat = unsafe { std::slice::from_raw_parts(colors.as_ptr().cast::<f32>(), 3 * colors.len()) };
    for (o, &x) in rgb.iter_mut().zip(flat) {
        *o = quantise(x);
    }
}
const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);

struct Tracer<'a, A> {
    world: World<'a>,
    accel: &'a A,
}

/// What shading needs of the scene besides the mesh's kernel: the primitive objects' queries and
/// the surface at a hit. Not generic over the kernel, so compiled once, not once per kernel.
#[derive(Clone, Copy)]
struct World<'a> {
    scene: &'a Scene,
    mesh: &'a Mesh,
}

impl World<'_> {
    /// Closest hit over the primitive objects (not the mesh) in `(0, t_max)`. Inlined into the
    /// closest-hit step: out of line, its `Option<Hit>` is returned through memory on every ray.
    #[inline(always)]
    fn intersect_objects<S: Stats>(&self, ray: &Ray, t_max: f32, stats: &mut S) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        for (i, s) in self.scene.spheres.iter().enumerate() {
            stats.object_test();
            if let Some(t) = intersect_sphere(ray, s.center, s.radius, 0.0, t_best) {
                t_best = t;
                best = Some(Hit { t, u: 0.0, v: 0.0, object: ObjectId::Sphere(i as u32) });
            }
        }
        for (i, p) in self.scene.planes.iter().enumerate() {
            stats.object_test();
            if let Some(t) = intersect_plane(ray, p.point, p.normal, 0.0, t_best) {
                t_best = t;
                best = Some(Hit { t, u: 0.0, v: 0.0, object: ObjectId::Plane(i as u32) });
            }
        }
        best
    }

    /// Whether a primitive object (not the mesh) lies on the ray in `(0, t_max)`.
    fn objects_occlude_counted<S: Stats>(&self, ray: &Ray, t_max: f32, stats: &mut S) -> bool {
        for s in &self.scene.spheres {
            stats.object_test();
            if intersect_sphere(ray, s.center, s.radius, 0.0, t_max).is_some() {
                return true;
            }
        }
        for p in &self.scene.planes {
            stats.object_test();
            if intersect_plane(ray, p.point, p.normal, 0.0, t_max).is_some() {
                return true;
            }
        }
        false
    }

    /// As [`World::objects_occlude_counted`], uncounted (timed renders).
    fn objects_occlude(&self, ray: &Ray, t_max: f32) -> bool {
        self.objects_occlude_counted(ray, t_max, &mut NoStats)
    }

    /// Geometric normal, shading normal and material index at a hit.
    fn surface(&self, hit: &Hit, p: Vec3) -> (Vec3, Vec3, u32) {
        let scene = self.scene;
        match hit.object {
            ObjectId::Triangle(i) => {
                let (ng, ns) = self.mesh.normals(i as usize, hit.u, hit.v);
                (ng, ns, scene.mesh_material)
            }
            ObjectId::Sphere(i) => {
                let s = &scene.spheres[i as usize];
                let n = (p - s.center) / s.radius;
                (n, n, s.material)
            }
            ObjectId::Plane(i) => {
                let pl = &scene.planes[i as usize];
                let m = match pl.checker {
                    Some((size, m2)) => {
                        let t1 = pl.normal.any_orthonormal_vector();
                        let t2 = pl.normal.cross(t1);
                        let d = p - pl.point;
                        let (a, b) = ((d.dot(t1) / size).floor() as i64, (d.dot(t2) / size).floor() as i64);
                        if (a + b).rem_euclid(2) == 0 { pl.material } else { m2 }
                    }
                    None => pl.material,
                };
                (pl.normal, pl.normal, m)
            }
        }
    }

    /// The surface point of a hit as shading sees it (normals facing the ray).
    pub(crate) fn surface_point(&self, ray: &Ray, hit: &Hit) -> Surface {
        let p = ray.at(hit.t);
        let (ng, ns, mat) = self.surface(hit, p);
        // Face the normals towards the ray; `front` says whether the ray enters the surface.
        let front = ray.dir.dot(ng) < 0.0;
        let (ng, mut ns) = if front { (ng, ns) } else { (-ng, -ns) };
        if ns.dot(ng) <= 0.0 {
            ns = ng;
        }
        let p_out = p + self.scene.epsilon * ng;
        Surface { p, p_out, ng, ns, front, mat }
    }
}

/// The closest hit given the primitives' closest hit and the mesh's, found within it.
#[inline]
fn with_mesh_hit(objects: Option<Hit>, mesh: Option<TriHit>) -> Option<Hit> {
    match mesh {
        Some((t, u, v, tri)) => Some(Hit { t, u, v, object: ObjectId::Triangle(tri) }),
        None => objects,
    }
}

/// Takes one ray from the budget; false when it is spent.
#[inline]
fn spend(budget: &mut u32) -> bool {
    let ok = *budget > 0;
    *budget = budget.saturating_sub(1);
    ok
}

#[inline]
fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

impl<A: MeshAccel> Tracer<'_, A> {
    /// Row `y` of a counting render.
    fn row(&self, basis: &CameraBasis, y: u32, w: u32) -> Row {
        let mut stats = Counters::default();
        let mut rgb = Vec::with_capacity(3 * w as usize);
        let mut ids = Vec::with_capacity(w as usize);
        let mut tests = Vec::with_capacity(w as usize);
        for x in 0..w {
            let before = stats.triangle_tests_so_far();
            let ray = basis.ray(x, y);
            let (c, id) = self.trace_primary(&ray, &mut stats);
            rgb.extend_from_slice(&to_rgb8(c));
            ids.push(id);
            tests.push((stats.triangle_tests_so_far() - before).min(u32::MAX as u64) as u32);
        }
        Row { rgb, ids, tests, counters: stats }
    }

    fn trace_primary<S: Stats>(&self, ray: &Ray, stats: &mut S) -> (Vec3, u32) {
        stats.ray(RayKind::Primary);
        let hit = self.intersect(ray, f32::INFINITY, stats);
        self.shade_primary(ray, hit, stats)
    }

    /// A primary ray's colour and ID from its closest hit.
    fn shade_primary<S: Stats>(&self, ray: &Ray, hit: Option<Hit>, stats: &mut S) -> (Vec3, u32) {
        match hit {
            Some(hit) => (self.shade(ray, &hit, 0, &mut { MAX_SECONDARY_RAYS }, stats), hit.object.to_id()),
            None => (self.world.scene.background, NO_HIT_ID),
        }
    }

    /// A secondary ray's colour; `budget` is what is left of [`MAX_SECONDARY_RAYS`] (this ray is
    /// paid for already).
    fn trace<S: Stats>(&self, ray: &Ray, depth: u32, kind: RayKind, budget: &mut u32, stats: &mut S) -> Vec3 {
        stats.ray(kind);
        match self.intersect(ray, f32::INFINITY, stats) {
            Some(hit) => self.shade(ray, &hit, depth, budget, stats),
            None => self.world.scene.background,
        }
    }

    /// Closest hit over every object in `(0, t_max)`.
    fn intersect<S: Stats>(&self, ray: &Ray, t_max: f32, stats: &mut S) -> Option<Hit> {
        let best = self.world.intersect_objects(ray, t_max, stats);
        let t_best = best.map_or(t_max, |h| h.t);
        with_mesh_hit(best, self.accel.intersect(ray, 0.0, t_best, stats))
    }

    /// Whether anything lies on the ray in `(0, t_max)`: the cheap objects first, then the mesh.
    fn occluded<S: Stats>(&self, ray: &Ray, t_max: f32, stats: &mut S) -> bool {
        self.world.objects_occlude_counted(ray, t_max, stats) || self.accel.occluded(ray, 0.0, t_max, stats)
    }

    fn shade<S: Stats>(&self, ray: &Ray, hit: &Hit, depth: u32, budget: &mut u32, stats: &mut S) -> Vec3 {
        let scene = self.world.scene;
        let s = self.world.surface_point(ray, hit);
        let mat = &scene.materials[s.mat as usize];
        let mut local = scene.ambient_light * mat.ambient;
        for light in &scene.lights {
            let Some((shadow, dist, n_dot_l)) = light_ray(&s, light) else { continue };
            stats.ray(RayKind::Shadow);
            if self.occluded(&shadow, dist, stats) {
                continue;
            }
            add_light(&mut local, mat, light, shadow.dir, n_dot_l, s.ns, -ray.dir);
        }
        let (kr, kt) = (mat.reflectivity, mat.transparency);
        let mut color = local * (1.0 - kr - kt).max(0.0);
        // `MAX_DEPTH` here too, so that a scene that skipped `Scene::validate` cannot overflow the
        // stack.
        if depth < scene.max_depth.min(MAX_DEPTH) {
            if kr > 0.0 && spend(budget) {
                let r = reflection_ray(ray, &s);
                color += kr * self.trace(&r, depth + 1, RayKind::Reflection, budget, stats);
            }
            if kt > 0.0 && spend(budget) {
                let (r, kind) = transmission_ray(ray, &s, mat, scene.epsilon);
                color += kt * self.trace(&r, depth + 1, kind, budget, stats);
            }
        }
        color
    }
}

/// A hit point as shading sees it: the point, the point lifted off the surface along the
/// geometric normal (where shadow and reflection rays start), the normals facing the incoming
/// ray, whether the ray enters the surface, and the material index.
pub(crate) struct Surface {
    pub p: Vec3,
    pub p_out: Vec3,
    pub ng: Vec3,
    pub ns: Vec3,
    pub front: bool,
    pub mat: u32,
}

/// The scene's camera eye and light positions (the `eye` kernel's tables).
fn viewpoints(scene: &Scene) -> Viewpoints {
    Viewpoints { eye: Some(scene.camera.look_from), lights: scene.lights.iter().map(|l| l.position).collect() }
}

/// The shadow ray towards `light` with its length and `n . l`, or `None` when the light sits on
/// the point or behind the surface (no shadow ray is sent then).
#[inline]
pub(crate) fn light_ray(s: &Surface, light: &Light) -> Option<(Ray, f32, f32)> {
    let to_light = light.position - s.p_out;
    let dist = to_light.length();
    if dist == 0.0 {
        return None;
    }
    let l = to_light / dist;
    let n_dot_l = s.ns.dot(l);
    if n_dot_l <= 0.0 {
        return None;
    }
    Some((Ray::new(s.p_out, l), dist, n_dot_l))
}

/// Adds an unblocked light's diffuse and Phong specular terms to `local`.
#[inline]
pub(crate) fn add_light(local: &mut Vec3, mat: &Material, light: &Light, l: Vec3, n_dot_l: f32, ns: Vec3, view: Vec3) {
    let lc = light.color * light.intensity;
    *local += mat.diffuse * lc * n_dot_l;
    // Without a specular colour the term adds zeros (`spec` is finite: a base in [0, 1 + 1e-6]
    // to a power in [0, 1e6]), which leave every byte of the image as it is; skipped, with its
    // `powf`.
    if mat.specular == Vec3::ZERO && (0.0..=1e6).contains(&mat.shininess) {
        return;
    }
    let r = reflect(-l, ns);
    let spec = r.dot(view).max(0.0).powf(mat.shininess);
    *local += mat.specular * lc * spec;
}

/// The mirror ray of a surface (about the shading normal, or the geometric one when that would
/// point into the surface).
#[inline]
pub(crate) fn reflection_ray(ray: &Ray, s: &Surface) -> Ray {
    let mut dir = reflect(ray.dir, s.ns);
    if dir.dot(s.ng) <= 0.0 {
        dir = reflect(ray.dir, s.ng);
    }
    Ray::new(s.p_out, dir.normalize())
}

/// The transmitted ray of a surface and its kind: refracted, or reflected on total internal
/// reflection (the transmitted share is reflected).
#[inline]
pub(crate) fn transmission_ray(ray: &Ray, s: &Surface, mat: &Material, eps: f32) -> (Ray, RayKind) {
    let eta = if s.front { 1.0 / mat.ior } else { mat.ior };
    let cos_i = (-ray.dir.dot(s.ns)).min(1.0);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        let dir = reflect(ray.dir, s.ns);
        (Ray::new(s.p_out, dir.normalize()), RayKind::Reflection)
    } else {
        let dir = eta * ray.dir + (eta * cos_i - k.sqrt()) * s.ns;
        let p_in = s.p - eps * s.ng;
        (Ray::new(p_in, dir.normalize()), RayKind::Refraction)
    }
}
