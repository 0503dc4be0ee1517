//! A binned-SAH bounding volume hierarchy over the mesh's triangles (cold code: the build).
//!
//! Layout after madmann91/bvh and tinybvh: flat 32-byte nodes in one array, the two children of an
//! interior node adjacent (`first`, `first + 1`), triangles reordered into leaf order in their own
//! [`TriangleSoA`] with the original index of each kept for hit records. Traversal is in
//! [`traverse`] (the hot file).
//!
//! Build: top-down, 16 centroid bins per axis, the surface area heuristic with a traversal cost of
//! 1 and a triangle cost of 1; a node becomes a leaf when no split is cheaper than testing its
//! triangles, when it holds at most [`MIN_LEAF`] triangles, or when its centroids coincide. Boxes
//! are grown by a relative 1e-6 of the mesh's extent so that rounding in the slab test can never
//! miss a triangle that touches a box face.

pub mod traverse;

use crate::triangle::TriangleSoA;
use glam::Vec3;

/// A node: its box, and either two children (`count == 0`, children at `first` and `first + 1`)
/// or `count` triangles from `first` in leaf order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Node {
    pub bmin: [f32; 3],
    pub first: u32,
    pub bmax: [f32; 3],
    pub count: u32,
}

#[derive(Clone, Debug)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    /// Triangles in leaf order.
    pub tris: TriangleSoA,
    /// Original (file-order) index of each leaf-order triangle.
    pub tri_ids: Vec<u32>,
}

const BINS: usize = 16;
/// Nodes with this many triangles or fewer are always leaves.
pub const MIN_LEAF: usize = 2;
/// Deepest tree the traversal stack supports.
pub const MAX_DEPTH: usize = 64;

#[derive(Clone, Copy)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb { lo: Vec3::splat(f32::INFINITY), hi: Vec3::splat(f32::NEG_INFINITY) };
    fn grow(&mut self, p: Vec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
    fn merge(&mut self, o: &Aabb) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }
    fn area(&self) -> f32 {
        let e = (self.hi - self.lo).max(Vec3::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

impl Bvh {
    /// Builds the hierarchy over `indices` (triangles of `positions`).
    pub fn build(positions: &[Vec3], indices: &[[u32; 3]]) -> Bvh {
        let n = indices.len();
        let mut boxes = Vec::with_capacity(n);
        let mut centroids = Vec::with_capacity(n);
        let mut all = Aabb::EMPTY;
        for t in indices {
            let mut b = Aabb::EMPTY;
            for &i in t {
                b.grow(positions[i as usize]);
            }
            all.merge(&b);
            centroids.push(0.5 * (b.lo + b.hi));
            boxes.push(b);
        }
        let pad = 1e-6 * (all.hi - all.lo).max_element().max(f32::MIN_POSITIVE);
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = vec![Node::default(); 1];
        // (node index, first, count, depth)
        let mut stack = vec![(0usize, 0usize, n, 0usize)];
        while let Some((ni, first, count, depth)) = stack.pop() {
            let mut b = Aabb::EMPTY;
            let mut cb = Aabb::EMPTY;
            for &t in &order[first..first + count] {
                b.merge(&boxes[t as usize]);
                cb.grow(centroids[t as usize]);
            }
            let make_leaf = |nodes: &mut Vec<Node>| {
                nodes[ni] = Node {
                    bmin: (b.lo - Vec3::splat(pad)).to_array(),
                    first: first as u32,
                    bmax: (b.hi + Vec3::splat(pad)).to_array(),
                    count: count as u32,
                };
            };
            let extent = cb.hi - cb.lo;
            if count <= MIN_LEAF || depth + 1 >= MAX_DEPTH || extent.max_element() <= 0.0 {
                make_leaf(&mut nodes);
                continue;
            }
            // Binned SAH over all three axes.
            let mut best = (f32::INFINITY, 0usize, 0usize); // (cost, axis, split bin)
            for axis in 0..3 {
                if extent[axis] <= 0.0 {
                    continue;
                }
                let scale = BINS as f32 / extent[axis];
                let mut bin_box = [Aabb::EMPTY; BINS];
                let mut bin_n = [0usize; BINS];
                for &t in &order[first..first + count] {
                    let k = (((centroids[t as usize][axis] - cb.lo[axis]) * scale) as usize).min(BINS - 1);
                    bin_n[k] += 1;
                    bin_box[k].merge(&boxes[t as usize]);
                }
                let mut left_area = [0.0f32; BINS];
                let mut left_n = [0usize; BINS];
                let (mut acc, mut accn) = (Aabb::EMPTY, 0);
                for k in 0..BINS - 1 {
                    acc.merge(&bin_box[k]);
                    accn += bin_n[k];
                    left_area[k] = acc.area();
                    left_n[k] = accn;
                }
                let (mut acc, mut accn) = (Aabb::EMPTY, 0);
                for k in (1..BINS).rev() {
                    acc.merge(&bin_box[k]);
                    accn += bin_n[k];
                    let (ln, rn) = (left_n[k - 1], accn);
                    if ln == 0 || rn == 0 {
                        continue;
                    }
                    let cost = left_area[k - 1] * ln as f32 + acc.area() * rn as f32;
                    if cost < best.0 {
                        best = (cost, axis, k);
                    }
                }
            }
            let leaf_cost = b.area() * count as f32;
            let split_cost = b.area() + best.0;
            if !best.0.is_finite() || split_cost >= leaf_cost {
                make_leaf(&mut nodes);
                continue;
            }
            let (axis, k) = (best.1, best.2);
            let scale = BINS as f32 / extent[axis];
            let slice = &mut order[first..first + count];
            // Partition: bins below k to the left (stable order inside each side is not needed).
            let mut i = 0;
            let mut j = slice.len();
            while i < j {
                let c = centroids[slice[i] as usize][axis];
                if ((((c - cb.lo[axis]) * scale) as usize).min(BINS - 1)) < k {
                    i += 1;
                } else {
                    j -= 1;
                    slice.swap(i, j);
                }
            }
            let left_count = i;
            let left = nodes.len();
            nodes.push(Node::default());
            nodes.push(Node::default());
            nodes[ni] = Node {
                bmin: (b.lo - Vec3::splat(pad)).to_array(),
                first: left as u32,
                bmax: (b.hi + Vec3::splat(pad)).to_array(),
                count: 0,
            };
            stack.push((left + 1, first + left_count, count - left_count, depth + 1));
            stack.push((left, first, left_count, depth + 1));
        }
        let reordered: Vec<[u32; 3]> = order.iter().map(|&t| indices[t as usize]).collect();
        Bvh { nodes, tris: TriangleSoA::new(positions, &reordered), tri_ids: order }
    }

    pub fn depth(&self) -> usize {
        fn d(nodes: &[Node], i: usize) -> usize {
            let n = nodes[i];
            if n.count > 0 { 1 } else { 1 + d(nodes, n.first as usize).max(d(nodes, n.first as usize + 1)) }
        }
        if self.nodes.is_empty() { 0 } else { d(&self.nodes, 0) }
    }
}
