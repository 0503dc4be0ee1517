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
//! those depths and the renderer keeps the recursive path for deeper scenes.
//!
//! Cold enough to allocate: a few vectors per row and level, none per ray.

use super::{MAX_SECONDARY_RAYS, Surface, Tracer, add_light, light_ray, reflection_ray, to_rgb8, transmission_ray};
use crate::brute::MeshAccel;
use crate::camera::CameraBasis;
use crate::ray::{Hit, NO_HIT_ID, Ray};
use crate::scene::MAX_DEPTH;
use glam::Vec3;

/// The deepest recursion the breadth-first path serves (see the header).
pub(crate) const MAX_WAVE_DEPTH: u32 = 10;
const _: () = assert!((1u32 << (MAX_WAVE_DEPTH + 1)) - 2 <= MAX_SECONDARY_RAYS);

/// No child ray.
const NONE: u32 = u32::MAX;

/// A ray of the row's tree: its closest hit, its children (reflection, transmission) with their
/// weights, and its colour (the local part until the children are added).
struct Node {
    ray: Ray,
    hit: Option<Hit>,
    children: [u32; 2],
    weights: [f32; 2],
    color: Vec3,
}

impl Node {
    fn new(ray: Ray) -> Node {
        Node { ray, hit: None, children: [NONE; 2], weights: [0.0; 2], color: Vec3::ZERO }
    }
}

/// A shadow ray of the level: the node and light it belongs to, and the scene query's answer.
struct Shadow {
    node: u32,
    light: u32,
    l: Vec3,
    n_dot_l: f32,
    blocked: bool,
}

impl<A: MeshAccel> Tracer<'_, A> {
    /// Row `y` of a timed render (no counters): its RGB8 pixels and primary IDs.
    pub(super) fn row_wavefront(&self, basis: &CameraBasis, y: u32, w: u32) -> (Vec<u8>, Vec<u32>) {
        let scene = self.scene;
        let max_depth = scene.max_depth.min(MAX_DEPTH);
        debug_assert!(max_depth <= MAX_WAVE_DEPTH);
        let mut nodes: Vec<Node> = (0..w).map(|x| Node::new(basis.ray(x, y))).collect();
        let mut level = 0..nodes.len();
        let mut depth = 0;
        while !level.is_empty() {
            self.closest_hits(&mut nodes[level.clone()]);
            let surfaces: Vec<(u32, Surface)> = level
                .clone()
                .filter_map(|i| nodes[i].hit.map(|h| (i as u32, self.surface_point(&nodes[i].ray, &h))))
                .collect();
            let shadows = self.shadow_block(&surfaces);
            let next = nodes.len();
            let mut k = 0;
            for (i, s) in &surfaces {
                let i = *i as usize;
                let mat = &scene.materials[s.mat as usize];
                let view = -nodes[i].ray.dir;
                let mut local = scene.ambient_light * mat.ambient;
                while k < shadows.len() && shadows[k].node as usize == i {
                    let sh = &shadows[k];
                    k += 1;
                    if !sh.blocked {
                        add_light(&mut local, mat, &scene.lights[sh.light as usize], sh.l, sh.n_dot_l, s.ns, view);
                    }
                }
                let (kr, kt) = (mat.reflectivity, mat.transparency);
                nodes[i].color = local * (1.0 - kr - kt).max(0.0);
                if depth < max_depth {
                    let ray = nodes[i].ray;
                    if kr > 0.0 {
                        nodes[i].children[0] = nodes.len() as u32;
                        nodes[i].weights[0] = kr;
                        nodes.push(Node::new(reflection_ray(&ray, s)));
                    }
                    if kt > 0.0 {
                        nodes[i].children[1] = nodes.len() as u32;
                        nodes[i].weights[1] = kt;
                        nodes.push(Node::new(transmission_ray(&ray, s, mat, scene.epsilon).0));
                    }
                }
            }
            level = next..nodes.len();
            depth += 1;
        }
        // Children come after their parents: walking back, every child is final before its parent.
        for i in (0..nodes.len()).rev() {
            if nodes[i].hit.is_none() {
                nodes[i].color = scene.background;
                continue;
            }
            let mut color = nodes[i].color;
            for c in 0..2 {
                let child = nodes[i].children[c];
                if child != NONE {
                    color += nodes[i].weights[c] * nodes[child as usize].color;
                }
            }
            nodes[i].color = color;
        }
        let mut rgb = Vec::with_capacity(3 * w as usize);
        let mut ids = Vec::with_capacity(w as usize);
        for n in &nodes[..w as usize] {
            rgb.extend_from_slice(&to_rgb8(n.color));
            ids.push(n.hit.map_or(NO_HIT_ID, |h| h.object.to_id()));
        }
        (rgb, ids)
    }

    /// Closest hits of a level's rays: the primitive objects ray by ray, then the mesh as one
    /// block within each ray's nearest object.
    fn closest_hits(&self, nodes: &mut [Node]) {
        let rays: Vec<Ray> = nodes.iter().map(|n| n.ray).collect();
        let mut t_max = Vec::with_capacity(rays.len());
        for n in nodes.iter_mut() {
            n.hit = self.intersect_objects(&n.ray, f32::INFINITY, &mut crate::counters::NoStats);
            t_max.push(n.hit.map_or(f32::INFINITY, |h| h.t));
        }
        let mut mesh_hits = vec![None; rays.len()];
        self.accel.intersect_many(&rays, 0.0, &t_max, &mut mesh_hits);
        for (n, m) in nodes.iter_mut().zip(mesh_hits) {
            n.hit = super::with_mesh_hit(n.hit, m);
        }
    }

    /// The level's shadow rays, node by node and light by light, answered as one block: the
    /// primitive objects ray by ray, then the mesh for the rays they do not block.
    fn shadow_block(&self, surfaces: &[(u32, Surface)]) -> Vec<Shadow> {
        let mut shadows = Vec::new();
        let (mut rays, mut dists) = (Vec::new(), Vec::new());
        for (i, s) in surfaces {
            for (li, light) in self.scene.lights.iter().enumerate() {
                if let Some((ray, dist, n_dot_l)) = light_ray(s, light) {
                    let blocked = self.objects_occlude(&ray, dist);
                    shadows.push(Shadow { node: *i, light: li as u32, l: ray.dir, n_dot_l, blocked });
                    if !blocked {
                        rays.push(ray);
                        dists.push(dist);
                    }
                }
            }
        }
        let mut blocked = vec![false; rays.len()];
        self.accel.occluded_many(&rays, 0.0, &dists, &mut blocked);
        let mut it = blocked.into_iter();
        for sh in shadows.iter_mut().filter(|sh| !sh.blocked) {
            sh.blocked = it.next().expect("one answer per mesh query");
        }
        shadows
    }
}
