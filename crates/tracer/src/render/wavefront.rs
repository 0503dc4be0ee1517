//! The timed renders' shading path: a row of pixels traced breadth first, so that every ray kind
//! meets the mesh in blocks ([`MeshAccel::intersect_many`], [`MeshAccel::occluded_many`]), which
//! the SIMD brute-force kernel tiles over chunks of triangles kept in L1.
//!
//! One level at a time: the level's rays find their closest hits as one block; the hits' shadow
//! rays (every light of every hit, in that order) are answered as one block; each hit's local
//! colour is then summed over its lights in light order; its reflection and transmission rays
//! form the next level. When no level is left, colours are combined from the deepest rays up,
//! each as `local * (1 - kr - kt) + kr * reflected + kt * transmitted`, added in that order. Every
//! value is the one the recursive path ([`Tracer::shade`]) computes, with the same helpers and
//! the same operations in the same order, so the image is the same (tests/render.rs compares
//! the timed render with the counting one, which runs the recursive path).
//!
//! The recursive path spends a per-primary budget of [`MAX_SECONDARY_RAYS`] depth first; breadth
//! first would spend it in another order. The budget cannot bind at depth [`MAX_WAVE_DEPTH`] or
//! less (a full tree has `2^(d+1) - 2` secondary rays, 2,046 at depth 10), so this path serves
//! those depths; deeper scenes get their primary rays as one block and are then shaded
//! recursively, pixel by pixel.
//!
//! No allocation per ray: each worker keeps its buffers ([`Wave`]) from row to row.

use super::{
    MAX_SECONDARY_RAYS, Surface, Tracer, World, add_light, light_ray, reflection_ray, to_rgb8, transmission_ray,
    with_mesh_hit, write_rgb8,
};
use crate::brute::{MeshAccel, TriHit};
use crate::camera::CameraBasis;
use crate::counters::NoStats;
use crate::ray::{Hit, Ray, hit_id};
use crate::scene::MAX_DEPTH;
use glam::Vec3;

/// The deepest recursion the breadth-first path serves (see the header).
pub(crate) const MAX_WAVE_DEPTH: u32 = 10;
const _: () = assert!((1u32 << (MAX_WAVE_DEPTH + 1)) - 2 <= MAX_SECONDARY_RAYS);

/// No child ray.
const NONE: u32 = u32::MAX;

/// The row's tree of rays, one entry per ray in structure-of-arrays form (the rays are handed
/// to the mesh as slices): closest hit, children (reflection, transmission) with their weights,
/// and colour (the local part until the children are added).
#[derive(Default)]
struct Tree {
    rays: Vec<Ray>,
    hits: Vec<Option<Hit>>,
    children: Vec<[u32; 2]>,
    weights: Vec<[f32; 2]>,
    color: Vec<Vec3>,
}

impl Tree {
    /// Empties the tree and fills it with row `y`'s `n` primary rays.
    fn start(&mut self, n: usize, basis: &CameraBasis, y: u32) {
        self.rays.clear();
        basis.row_rays(y, n as u32, &mut self.rays);
        self.hits.clear();
        self.hits.resize(n, None);
        self.children.clear();
        self.children.resize(n, [NONE; 2]);
        self.weights.clear();
        self.weights.resize(n, [0.0; 2]);
        self.color.clear();
        self.color.resize(n, Vec3::ZERO);
    }

    #[inline]
    fn push(&mut self, ray: Ray) -> u32 {
        self.rays.push(ray);
        self.hits.push(None);
        self.children.push([NONE; 2]);
        self.weights.push([0.0; 2]);
        self.color.push(Vec3::ZERO);
        (self.rays.len() - 1) as u32
    }
}

/// A shadow ray of the level: the ray it belongs to, its light, and the scene query's answer.
struct Shadow {
    node: u32,
    light: u32,
    l: Vec3,
    n_dot_l: f32,
    blocked: bool,
}

/// Buffers a row reuses from level to level.
#[derive(Default)]
struct Scratch {
    t_max: Vec<f32>,
    mesh_hits: Vec<Option<TriHit>>,
    surfaces: Vec<(u32, Surface)>,
    shadows: Vec<Shadow>,
    shadow_rays: Vec<Ray>,
    shadow_dists: Vec<f32>,
    blocked: Vec<bool>,
}

/// A worker's buffers, reused from row to row.
#[derive(Default)]
pub(crate) struct Wave {
    tree: Tree,
    sc: Scratch,
}

impl<A: MeshAccel> Tracer<'_, A> {
    /// Row `y` of a timed render (no counters): its RGB8 pixels into `rgb` and its primary IDs
    /// into `ids` (one row each). Only the mesh queries are generic over the kernel; the rest of
    /// each level is [`World`]'s, compiled once.
    pub(super) fn row_wavefront(&self, wave: &mut Wave, basis: &CameraBasis, y: u32, rgb: &mut [u8], ids: &mut [u32]) {
        let world = self.world;
        let max_depth = world.scene.max_depth.min(MAX_DEPTH);
        let w = ids.len();
        let Wave { tree, sc } = wave;
        tree.start(w, basis, y);
        if max_depth > MAX_WAVE_DEPTH {
            // Deeper than breadth first serves (see the header): the primary rays as one block,
            // then each pixel shaded recursively, as a counting render shades it.
            self.closest_hits(tree, 0..w, sc);
            for x in 0..w {
                let (c, id) = self.shade_primary(&tree.rays[x], tree.hits[x], &mut NoStats);
                rgb[3 * x..3 * x + 3].copy_from_slice(&to_rgb8(c));
                ids[x] = id;
            }
            return;
        }
        let mut level = 0..tree.rays.len();
        let mut depth = 0;
        while !level.is_empty() {
            self.closest_hits(tree, level.clone(), sc);
            world.shadow_rays(tree, level.clone(), sc);
            self.accel.occluded_many(&sc.shadow_rays, 0.0, &sc.shadow_dists, &mut sc.blocked);
            level = world.shade_level(tree, depth < max_depth, sc);
            depth += 1;
        }
        world.finish_row(tree, rgb, ids);
    }

    /// Closest hits of a level's rays: the primitive objects ray by ray, then the mesh as one
    /// block within each ray's nearest object.
    fn closest_hits(&self, tree: &mut Tree, level: std::ops::Range<usize>, sc: &mut Scratch) {
        self.world.object_hits(tree, level.clone(), sc);
        self.accel.intersect_many(&tree.rays[level.clone()], 0.0, &sc.t_max, &mut sc.mesh_hits);
        for (h, m) in tree.hits[level].iter_mut().zip(&sc.mesh_hits) {
            // Only a mesh hit changes the entry (read-modify-write of the 20-byte hits skipped
            // for the rest, most of a frame's primary rays).
            if m.is_some() {
                *h = with_mesh_hit(*h, *m);
            }
        }
    }
}

impl World<'_> {
    /// The primitive objects' closest hits of a level's rays into the tree, their distances into
    /// `sc.t_max`, and `sc.mesh_hits` emptied for the mesh's answers.
    fn object_hits(&self, tree: &mut Tree, level: std::ops::Range<usize>, sc: &mut Scratch) {
        sc.t_max.clear();
        sc.mesh_hits.clear();
        sc.mesh_hits.resize(level.len(), None);
        if self.scene.spheres.is_empty() && self.scene.planes.is_empty() {
            // Nothing but the mesh (the anchors' scene): the level's hits are `None` already
            // (`Tree::start`, `Tree::push`), and every ray is open to infinity.
            sc.t_max.resize(level.len(), f32::INFINITY);
            return;
        }
        for i in level.clone() {
            let hit = self.intersect_objects(&tree.rays[i], f32::INFINITY, &mut NoStats);
            tree.hits[i] = hit;
            sc.t_max.push(hit.map_or(f32::INFINITY, |h| h.t));
        }
    }

    /// The surfaces of a level's hits, and their shadow rays, ray by ray and light by light: the
    /// primitive objects answer each; the rays they do not block go to `sc.shadow_rays` for the
    /// mesh, as one block, with `sc.blocked` sized for its answers.
    fn shadow_rays(&self, tree: &Tree, level: std::ops::Range<usize>, sc: &mut Scratch) {
        sc.surfaces.clear();
        for i in level {
            if let Some(h) = tree.hits[i] {
                sc.surfaces.push((i as u32, self.surface_point(&tree.rays[i], &h)));
            }
        }
        sc.shadows.clear();
        sc.shadow_rays.clear();
        sc.shadow_dists.clear();
        for (i, s) in &sc.surfaces {
            for (li, light) in self.scene.lights.iter().enumerate() {
                if let Some((ray, dist, n_dot_l)) = light_ray(s, light) {
                    let blocked = self.objects_occlude(&ray, dist);
                    sc.shadows.push(Shadow { node: *i, light: li as u32, l: ray.dir, n_dot_l, blocked });
                    if !blocked {
                        sc.shadow_rays.push(ray);
                        sc.shadow_dists.push(dist);
                    }
                }
            }
        }
        sc.blocked.clear();
        sc.blocked.resize(sc.shadow_rays.len(), false);
    }

    /// With the mesh's shadow answers in `sc.blocked`: each hit's local colour summed over its
    /// lights in light order, and (when `spawn`) its reflection and transmission rays pushed as
    /// the next level, whose range is returned.
    fn shade_level(&self, tree: &mut Tree, spawn: bool, sc: &mut Scratch) -> std::ops::Range<usize> {
        let scene = self.scene;
        let mut it = sc.blocked.iter();
        for sh in sc.shadows.iter_mut().filter(|sh| !sh.blocked) {
            sh.blocked = *it.next().expect("one answer per mesh query");
        }
        let next = tree.rays.len();
        let mut k = 0;
        for (i, s) in &sc.surfaces {
            let i = *i as usize;
            let mat = &scene.materials[s.mat as usize];
            let view = -tree.rays[i].dir;
            let mut local = scene.ambient_light * mat.ambient;
            while k < sc.shadows.len() && sc.shadows[k].node as usize == i {
                let sh = &sc.shadows[k];
                k += 1;
                if !sh.blocked {
                    add_light(&mut local, mat, &scene.lights[sh.light as usize], sh.l, sh.n_dot_l, s.ns, view);
                }
            }
            let (kr, kt) = (mat.reflectivity, mat.transparency);
            tree.color[i] = local * (1.0 - kr - kt).max(0.0);
            if spawn {
                let ray = tree.rays[i];
                if kr > 0.0 {
                    tree.children[i][0] = tree.push(reflection_ray(&ray, s));
                    tree.weights[i][0] = kr;
                }
                if kt > 0.0 {
                    tree.children[i][1] = tree.push(transmission_ray(&ray, s, mat, scene.epsilon).0);
                    tree.weights[i][1] = kt;
                }
            }
        }
        next..tree.rays.len()
    }

    /// The row's colours combined from the deepest rays up, written as RGB8 into `rgb`, with the
    /// primary rays' IDs into `ids`.
    fn finish_row(&self, tree: &mut Tree, rgb: &mut [u8], ids: &mut [u32]) {
        let w = ids.len();
        let bg = self.scene.background;
        if tree.rays.len() == w {
            // No secondary rays: a hit's colour is its local colour, a miss's the background
            // (what the loop below gives without children), in one pass without its branches.
            for (c, h) in tree.color.iter_mut().zip(&tree.hits) {
                *c = if h.is_some() { *c } else { bg };
            }
        } else {
            // Children come after their parents: walking back, every child is final before its
            // parent.
            for i in (0..tree.rays.len()).rev() {
                if tree.hits[i].is_none() {
                    tree.color[i] = bg;
                    continue;
                }
                let mut color = tree.color[i];
                for c in 0..2 {
                    let child = tree.children[i][c];
                    if child != NONE {
                        color += tree.weights[i][c] * tree.color[child as usize];
                    }
                }
                tree.color[i] = color;
            }
        }
        write_rgb8(&tree.color[..w], rgb);
        for (id, h) in ids.iter_mut().zip(&tree.hits[..w]) {
            *id = hit_id(h);
        }
    }
}
