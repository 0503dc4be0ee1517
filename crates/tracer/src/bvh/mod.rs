//! A binned-SAH bounding volume hierarchy over the mesh's triangles (cold code: the build).
//!
//! Layout after madmann91/bvh and tinybvh: flat 32-byte nodes in one array, the two children of an
//! interior node adjacent (`first`, `first + 1`), triangles reordered into leaf order in their own
//! records ([`TriangleAoS`], what the binary traversal's leaves read), with the original index of
//! each kept for hit records. Traversal is in [`traverse`] (the hot file). The renderer
//! traverses the same tree collapsed to 8-wide nodes ([`wide`], built here too, and
//! [`wide_traverse`]), whose leaves hold their triangles in blocks of 8 lanes ([`MtBlock`]).
//!
//! Build: top-down, 16 centroid bins per axis (all three binned in one pass over the node's
//! triangles, which are moved as records so the passes read memory in order), the surface area
//! heuristic with a traversal cost of 1 and a cost of 1 per block of [`BLOCK`] triangles a leaf
//! fills (one SIMD test each, as Embree prices its Triangle4 blocks; so every node of at most 8
//! triangles is a leaf); a node becomes a leaf when no split is cheaper than testing its triangles,
//! when it holds at most [`MIN_LEAF`] triangles, or when its centroids coincide. Measured against a
//! cost of 1 per triangle (leaves of 2 to 3 triangles, tested one at a time), interleaved renders
//! of the anchors' scene at 640x480, one thread, 6 each: 1,000,000 triangles 70.2 -> 55.0 ms
//! (medians; the prefetch of 447d9e2 in both). Boxes are grown by a relative 1e-6 of the mesh's
//! extent so that rounding in the slab test can never miss a triangle that touches a box face.
//! Subtrees of at least `PAR_MIN` triangles build their two children on two rayon tasks; the pieces
//! are laid out in one array at the end in a fixed order (`Built::place`), so the tree and its
//! layout are the same on any number of threads (tests/bvh.rs).

pub mod traverse;
pub mod wide;
pub mod wide_traverse;

use crate::triangle::{BLOCK, MtBlock, TriangleAoS};
use glam::{Vec3, Vec3A};

/// Whether a traversal can run on `ray`: finite origin and direction, a finite start, a
/// distance that is a number. A ray of NaNs enters every box (each comparison with NaN fails
/// the other way) and overflowed the fixed traversal stack; it hits nothing, as every
/// brute-force test already says of it (one branch a ray, not a node).
#[inline(always)]
pub(crate) fn traceable(ray: &crate::ray::Ray, t_min: f32, t_max: f32) -> bool {
    ray.origin.is_finite() && ray.dir.is_finite() && t_min.is_finite() && !t_max.is_nan()
}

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
    /// Triangles in leaf order, as records: what the traversals' leaves read ([`TriangleAoS`]).
    /// No structure-of-arrays copy is kept: nothing of the BVH reads one, and its 72 bytes per
    /// triangle of fresh pages were a page fault per 4 KiB in every build.
    pub recs: TriangleAoS,
    /// Original (file-order) index of each leaf-order triangle.
    pub tri_ids: Vec<u32>,
    /// The same tree collapsed to 8-wide nodes ([`wide`]), over the same leaves.
    pub wide: Vec<wide::WideNode>,
    /// The wide leaves' triangles in blocks of [`BLOCK`] ([`MtBlock`]), each leaf's blocks
    /// contiguous, the leaves in the order the collapse meets them (depth first): what the wide
    /// traversal's Möller–Trumbore leaves read.
    pub blocks: Vec<MtBlock>,
    /// Leaf-order index of each block's first triangle (the record path of the other full tests).
    pub block_first: Vec<u32>,
}

const BINS: usize = 16;
/// Nodes with this many triangles or fewer are always leaves.
pub const MIN_LEAF: usize = 2;
/// Deepest tree the traversal stack supports.
pub const MAX_DEPTH: usize = 64;

#[derive(Clone, Copy)]
struct Aabb {
    lo: Vec3A,
    hi: Vec3A,
}

impl Aabb {
    const EMPTY: Aabb = Aabb { lo: Vec3A::splat(f32::INFINITY), hi: Vec3A::splat(f32::NEG_INFINITY) };
    #[inline(always)]
    fn grow(&mut self, p: Vec3A) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
    #[inline(always)]
    fn merge(&mut self, o: &Aabb) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }
    #[inline(always)]
    fn area(&self) -> f32 {
        let e = (self.hi - self.lo).max(Vec3A::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

/// A triangle during the build: its box and its file index, moved as one record (the partition
/// swaps records, so the binning passes read memory in order). The centroid is `0.5 (lo + hi)`.
#[derive(Clone, Copy)]
struct Prim {
    b: Aabb,
    id: u32,
}

impl Prim {
    #[inline(always)]
    fn c(&self) -> Vec3A {
        0.5 * (self.b.lo + self.b.hi)
    }
}

/// Subtrees with at least this many triangles build their two children on two rayon tasks.
/// Measured (warm builds, median of 21, interleaved runs of both binaries, 2 threads): 512
/// against 2,048 took the 1,692-triangle sphere from 0.46-0.62 ms to 0.37-0.38 ms; 3,966 and
/// 11,002 triangles, already split in parallel at the top, did not change beyond the noise.
const PAR_MIN: usize = 512;
/// Nodes with at least this many triangles bin them on rayon tasks, in chunks of `BIN_CHUNK`.
const PAR_BIN_MIN: usize = 1 << 16;
const BIN_CHUNK: usize = 1 << 14;

/// Per axis and bin: the triangle count and the union of the triangles' boxes.
#[derive(Clone, Copy)]
struct Bins {
    n: [[u32; BINS]; 3],
    b: [[Aabb; BINS]; 3],
}

impl Bins {
    const EMPTY: Bins = Bins { n: [[0; BINS]; 3], b: [[Aabb::EMPTY; BINS]; 3] };

    /// Bins `prims` by centroid (bin `k` of an axis is `(c - cb.lo) * scale`, clamped). Above 32
    /// triangles, odd and even ones go to two sets merged at the end: neighbours in memory often
    /// share a bin, and one set chains every update through the same box.
    fn of(prims: &[Prim], cb_lo: Vec3A, scale: Vec3A) -> Bins {
        if prims.len() < 32 {
            let mut bins = Bins::EMPTY;
            prims.iter().for_each(|p| bins.add(p, cb_lo, scale));
            return bins;
        }
        let (mut a, mut b) = (Bins::EMPTY, Bins::EMPTY);
        let pairs = prims.chunks_exact(2);
        if let [p] = pairs.remainder() {
            a.add(p, cb_lo, scale);
        }
        for pq in pairs {
            a.add(&pq[0], cb_lo, scale);
            b.add(&pq[1], cb_lo, scale);
        }
        a.merge(b)
    }

    #[inline(always)]
    fn add(&mut self, p: &Prim, cb_lo: Vec3A, scale: Vec3A) {
        let k = bin_index(p.c(), cb_lo, scale);
        for axis in 0..3 {
            let k = k[axis] as usize;
            self.n[axis][k] += 1;
            self.b[axis][k].merge(&p.b);
        }
    }

    /// Exact (integer counts, min/max), so the order of merging cannot change the result.
    fn merge(mut self, o: Bins) -> Bins {
        for axis in 0..3 {
            for k in 0..BINS {
                self.n[axis][k] += o.n[axis][k];
                self.b[axis][k].merge(&o.b[axis][k]);
            }
        }
        self
    }
}

/// The bins of centroid `c` on the three axes: `min(trunc((c - lo) * scale), BINS - 1)` (the
/// partition's scalar `bin_of`), clamped before the conversion, which is one SSE2 instruction.
#[inline(always)]
fn bin_index(c: Vec3A, lo: Vec3A, scale: Vec3A) -> [i32; 4] {
    let kf = ((c - lo) * scale).min(Vec3A::splat((BINS - 1) as f32));
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{__m128, __m128i, _mm_cvttps_epi32, _mm_storeu_si128};
        let mut k = [0i32; 4];
        // SAFETY: SSE2 is part of x86_64; the store writes the 16 bytes of `k`.
        unsafe { _mm_storeu_si128(k.as_mut_ptr() as *mut __m128i, _mm_cvttps_epi32(__m128::from(kf))) };
        k
    }
    #[cfg(not(target_arch = "x86_64"))]
    [kf.x as i32, kf.y as i32, kf.z as i32, 0]
}

/// A node's split: the left count, and each side's box and centroid box.
struct Split {
    cut: usize,
    b: [Aabb; 2],
    cb: [Aabb; 2],
}

/// The SAH's cost of testing `n` triangles: the leaf blocks they fill ([`MtBlock`], one SIMD
/// test each, as Embree's SAH prices its Triangle4 blocks).
#[inline(always)]
fn blocks(n: usize) -> f32 {
    n.div_ceil(BLOCK) as f32
}

/// The split of a node with box `b` and centroid box `cb`, or `None` when it becomes a leaf:
/// binned SAH over all three axes in one pass, then the in-place partition, which also gathers
/// the children's centroid boxes (their boxes come from the bins), so no pass recomputes bounds.
fn split(prims: &mut [Prim], b: &Aabb, cb: &Aabb, depth: usize) -> Option<Split> {
    let count = prims.len();
    let extent = cb.hi - cb.lo;
    if count <= MIN_LEAF || depth + 1 >= MAX_DEPTH || extent.max_element() <= 0.0 {
        return None;
    }
    let scale = Vec3A::select(extent.cmpgt(Vec3A::ZERO), Vec3A::splat(BINS as f32) / extent, Vec3A::ZERO);
    let bins = if count >= PAR_BIN_MIN {
        use rayon::prelude::*;
        prims.par_chunks(BIN_CHUNK).map(|c| Bins::of(c, cb.lo, scale)).reduce(|| Bins::EMPTY, Bins::merge)
    } else {
        Bins::of(prims, cb.lo, scale)
    };
    let mut best = (f32::INFINITY, 0usize, 0usize); // (cost, axis, split bin)
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        // Only the non-empty bins: an empty bin's box is `EMPTY`, whose merge changes nothing, so
        // every cut between two non-empty bins `i < j` has the cost of the cut at `j`, which the
        // sweep over all bins (from the top, strictly cheaper wins) would have kept. Same cuts,
        // same costs, same tree; a node of a few triangles fills few of the 16 bins.
        let (bin_box, bin_n) = (&bins.b[axis], &bins.n[axis]);
        let mut full = [0usize; BINS];
        let mut m = 0;
        for (k, &n) in bin_n.iter().enumerate() {
            full[m] = k;
            m += (n > 0) as usize;
        }
        let full = &full[..m];
        let mut left_area = [0.0f32; BINS];
        let mut left_n = [0usize; BINS];
        let (mut acc, mut accn) = (Aabb::EMPTY, 0);
        for (p, &k) in full.iter().enumerate().take(m.saturating_sub(1)) {
            acc.merge(&bin_box[k]);
            accn += bin_n[k] as usize;
            left_area[p] = acc.area();
            left_n[p] = accn;
        }
        let (mut acc, mut accn) = (Aabb::EMPTY, 0);
        for p in (1..m).rev() {
            let k = full[p];
            acc.merge(&bin_box[k]);
            accn += bin_n[k] as usize;
            let (ln, rn) = (left_n[p - 1], accn);
            let cost = left_area[p - 1] * blocks(ln) + acc.area() * blocks(rn);
            if cost < best.0 {
                best = (cost, axis, k);
            }
        }
    }
    let leaf_cost = b.area() * blocks(count);
    let split_cost = b.area() + best.0;
    if !best.0.is_finite() || split_cost >= leaf_cost {
        return None;
    }
    let (axis, k) = (best.1, best.2);
    let (mut lb, mut rb) = (Aabb::EMPTY, Aabb::EMPTY);
    for (i, bb) in bins.b[axis].iter().enumerate() {
        if i < k { lb.merge(bb) } else { rb.merge(bb) }
    }
    // Partition: bins below k to the left (stable order inside each side is not needed).
    let (lo, sc) = (cb.lo[axis], scale[axis]);
    let bin_of = |c: f32| (((c - lo) * sc) as usize).min(BINS - 1);
    let (mut lcb, mut rcb) = (Aabb::EMPTY, Aabb::EMPTY);
    let (mut i, mut j) = (0, prims.len());
    while i < j {
        let c = prims[i].c();
        if bin_of(c[axis]) < k {
            lcb.grow(c);
            i += 1;
        } else {
            rcb.grow(c);
            j -= 1;
            prims.swap(i, j);
        }
    }
    Some(Split { cut: i, b: [lb, rb], cb: [lcb, rcb] })
}

/// A subtree as the parallel build returns it: built serially (its nodes, the root at 0, child
/// indices relative to the array), or split on two rayon tasks (the root's box and the two
/// halves). [`Built::place`] lays the pieces out in one array at the end; before, each parallel
/// level concatenated, and so copied, every node below it.
enum Built {
    Flat(Vec<Node>),
    Split(Node, Box<(Built, Built)>),
}

impl Built {
    fn len(&self) -> usize {
        match self {
            Built::Flat(v) => v.len(),
            Built::Split(_, lr) => 1 + lr.0.len() + lr.1.len(),
        }
    }

    /// Writes the subtree into `out`: its root at `root`, its other nodes from `rest` on, in the
    /// order `[root, left root, right root, rest of left, rest of right]` (recursively) with the
    /// root left out, so relative index `j >= 1` lands at `rest + j - 1`. The layout, and so the
    /// tree, depends only on the splits: not on the thread count or the scheduling.
    fn place(self, root: usize, rest: usize, out: &mut [Node]) {
        let remap =
            |n: &Node| if n.count > 0 { *n } else { Node { first: (n.first as usize + rest - 1) as u32, ..*n } };
        match self {
            Built::Flat(v) => {
                out[root] = remap(&v[0]);
                for (o, n) in out[rest..rest + v.len() - 1].iter_mut().zip(&v[1..]) {
                    *o = remap(n);
                }
            }
            Built::Split(node, lr) => {
                out[root] = Node { first: rest as u32, ..node };
                let (l, r) = *lr;
                let (l_rest, r_rest) = (rest + 2, rest + 2 + l.len() - 1);
                l.place(rest, l_rest, out);
                r.place(rest + 1, r_rest, out);
            }
        }
    }
}

/// Builds the subtree over `prims` (leaf-order triangles `first..first + prims.len()`, box `b`,
/// centroid box `cb`). Large subtrees build their children in parallel ([`Built::Split`]), so
/// the tree and its layout do not depend on the thread count or the scheduling.
fn subtree(prims: &mut [Prim], b: Aabb, cb: Aabb, first: usize, depth: usize, pad: f32) -> Built {
    let boxed = |b: &Aabb, first: usize, count: usize| Node {
        bmin: (b.lo - Vec3A::splat(pad)).to_array(),
        first: first as u32,
        bmax: (b.hi + Vec3A::splat(pad)).to_array(),
        count: count as u32,
    };
    if prims.len() >= PAR_MIN {
        let Some(s) = split(prims, &b, &cb, depth) else { return Built::Flat(vec![boxed(&b, first, prims.len())]) };
        let cut = s.cut;
        let (lp, rp) = prims.split_at_mut(cut);
        let (l, r) = rayon::join(
            || subtree(lp, s.b[0], s.cb[0], first, depth + 1, pad),
            || subtree(rp, s.b[1], s.cb[1], first + cut, depth + 1, pad),
        );
        return Built::Split(boxed(&b, 1, 0), Box::new((l, r)));
    }
    let mut nodes = Vec::with_capacity(prims.len());
    nodes.push(Node::default());
    // (node index, offset into prims, count, depth, box, centroid box)
    let mut stack = vec![(0usize, 0usize, prims.len(), depth, b, cb)];
    while let Some((ni, at, count, depth, b, cb)) = stack.pop() {
        let slice = &mut prims[at..at + count];
        let Some(s) = split(slice, &b, &cb, depth) else {
            nodes[ni] = boxed(&b, first + at, count);
            continue;
        };
        let left = nodes.len();
        nodes.push(Node::default());
        nodes.push(Node::default());
        nodes[ni] = boxed(&b, left, 0);
        stack.push((left + 1, at + s.cut, count - s.cut, depth + 1, s.b[1], s.cb[1]));
        stack.push((left, at, s.cut, depth + 1, s.b[0], s.cb[0]));
    }
    Built::Flat(nodes)
}

impl Bvh {
    /// Builds the hierarchy over `indices` (triangles of `positions`). Uses the rayon pool it is
    /// called in for large meshes; the result is the same for any thread count.
    pub fn build(positions: &[Vec3], indices: &[[u32; 3]]) -> Bvh {
        use rayon::prelude::*;
        let prim = |(id, t): (usize, &[u32; 3])| {
            let mut b = Aabb::EMPTY;
            for &i in t {
                b.grow(Vec3A::from(positions[i as usize]));
            }
            Prim { b, id: id as u32 }
        };
        let mut prims: Vec<Prim> = if indices.len() >= PAR_MIN {
            indices.par_iter().enumerate().map(prim).collect()
        } else {
            indices.iter().enumerate().map(prim).collect()
        };
        let bounds = |ps: &[Prim]| {
            let (mut b, mut cb) = (Aabb::EMPTY, Aabb::EMPTY);
            for p in ps {
                b.merge(&p.b);
                cb.grow(p.c());
            }
            (b, cb)
        };
        let merge = |(mut b, mut cb): (Aabb, Aabb), (ob, ocb): (Aabb, Aabb)| {
            b.merge(&ob);
            cb.merge(&ocb);
            (b, cb)
        };
        let (all, call) = prims.par_chunks(BIN_CHUNK).map(bounds).reduce(|| (Aabb::EMPTY, Aabb::EMPTY), merge);
        let pad = 1e-6 * (all.hi - all.lo).max_element().max(f32::MIN_POSITIVE);
        let built = subtree(&mut prims, all, call, 0, 0, pad);
        let mut nodes = vec![Node::default(); built.len()];
        built.place(0, 1, &mut nodes);
        let order: Vec<u32> = prims.par_iter().map(|p| p.id).collect();
        let recs = TriangleAoS::reordered(positions, indices, &order);
        let mut bvh =
            Bvh { nodes, recs, tri_ids: order, wide: Vec::new(), blocks: Vec::new(), block_first: Vec::new() };
        (bvh.wide, bvh.blocks, bvh.block_first) = wide::collapse(&bvh);
        bvh
    }

    pub fn depth(&self) -> usize {
        fn d(nodes: &[Node], i: usize) -> usize {
            let n = nodes[i];
            if n.count > 0 { 1 } else { 1 + d(nodes, n.first as usize).max(d(nodes, n.first as usize + 1)) }
        }
        if self.nodes.is_empty() { 0 } else { d(&self.nodes, 0) }
    }
}
