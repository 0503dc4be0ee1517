//! The 8-wide BVH collapsed from the binary SAH tree (cold code: the collapse).
//!
//! Layout after Embree's BVH8 and Ylitie et al. 2017 ("Efficient incoherent ray traversal on
//! GPUs through compressed wide BVHs"): one 256-byte node holds the boxes of its 8 children in
//! structure-of-arrays form (`b[0..3]` the minima per axis, `b[3..6]` the maxima, 8 lanes each),
//! so one AVX2 step tests all 8 boxes; then per child either a node index (`count == 0`) or a
//! leaf's first block and triangle count. Unused slots have the empty box (min `+inf`, max
//! `-inf`), which the traversal's sign-ordered slab test can never enter. A leaf's triangles are
//! copied into blocks of 8 lanes ([`MtBlock`], after Embree's Triangle4: one AVX2 Möller–Trumbore
//! per block), laid out as the collapse meets the leaves, so a leaf is one run of 320-byte
//! blocks; each block keeps the leaf-order index of its first triangle ([`Bvh::block_first`])
//! for the tests that read the records.
//!
//! Collapse (greedy, as in Embree's BVH8 builder and tinybvh's `BVH8`): a wide node starts with
//! the two children of a binary interior node, then repeatedly replaces the interior child of
//! largest surface area by its two children, until it has 8 children or only leaves. Leaves and
//! the triangle order are the binary tree's own ([`Bvh::recs`], [`Bvh::tri_ids`]); every binary
//! leaf is one wide slot, so every triangle is in exactly one wide leaf. Deterministic: ties in
//! area go to the earlier child, and nodes are numbered in one depth-first order. The traversal is
//! in [`super::wide_traverse`] (the hot file).

use super::{Bvh, Node};
use crate::triangle::{BLOCK, MtBlock};

/// Children per wide node.
pub const WIDTH: usize = 8;

/// A wide node: 8 child boxes (SoA: `b[axis]` minima, `b[3 + axis]` maxima) and 8 child refs.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct WideNode {
    pub b: [[f32; WIDTH]; 6],
    /// Interior child (`count == 0`): its wide node index; leaf: its first block in
    /// [`Bvh::blocks`] (the leaf's first leaf-order triangle is that block's [`Bvh::block_first`]).
    pub child: [u32; WIDTH],
    /// Triangles of a leaf child; 0 for an interior child or an empty slot.
    pub count: [u32; WIDTH],
}

impl WideNode {
    pub const EMPTY: WideNode = WideNode {
        b: [
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
        ],
        child: [0; WIDTH],
        count: [0; WIDTH],
    };

    /// Whether slot `k` holds a child (empty slots have the empty box).
    pub fn used(&self, k: usize) -> bool {
        self.b[0][k] <= self.b[3][k]
    }
}

/// Appends the blocks of leaf-order triangles `first..first + count` to `blocks`.
fn push_blocks(bvh: &Bvh, first: usize, count: usize, blocks: &mut Vec<MtBlock>, block_first: &mut Vec<u32>) {
    for start in (first..first + count).step_by(BLOCK) {
        let mut b = MtBlock::EMPTY;
        for (l, i) in (start..(first + count).min(start + BLOCK)).enumerate() {
            let m = &bvh.recs.mt[i];
            for a in 0..3 {
                b.v0[a][l] = m.v0[a];
                b.e1[a][l] = m.e1[a];
                b.e2[a][l] = m.e2[a];
            }
            b.id[l] = bvh.tri_ids[i];
        }
        blocks.push(b);
        block_first.push(start as u32);
    }
}

fn area(n: &Node) -> f32 {
    let e = [0, 1, 2].map(|a| (n.bmax[a] - n.bmin[a]).max(0.0));
    e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
}

/// The binary children a wide node over binary node `root` gets (at most [`WIDTH`]).
fn open(nodes: &[Node], root: usize, out: &mut Vec<usize>) {
    out.clear();
    let r = &nodes[root];
    if r.count > 0 {
        out.push(root);
        return;
    }
    out.extend([r.first as usize, r.first as usize + 1]);
    while out.len() < WIDTH {
        let mut pick: Option<(usize, f32)> = None;
        for (k, &c) in out.iter().enumerate() {
            if nodes[c].count == 0 && pick.is_none_or(|(_, a)| area(&nodes[c]) > a) {
                pick = Some((k, area(&nodes[c])));
            }
        }
        let Some((k, _)) = pick else { break };
        let n = nodes[out[k]];
        out[k] = n.first as usize;
        out.insert(k + 1, n.first as usize + 1);
    }
}

/// Collapses the binary tree of `bvh` into wide nodes, the root at 0, and lays out the leaves'
/// blocks (with each block's first leaf-order triangle).
pub fn collapse(bvh: &Bvh) -> (Vec<WideNode>, Vec<MtBlock>, Vec<u32>) {
    let nodes = &bvh.nodes;
    let mut wide = vec![WideNode::EMPTY];
    let (mut blocks, mut block_first) = (Vec::new(), Vec::new());
    if nodes.is_empty() || bvh.recs.is_empty() {
        return (wide, blocks, block_first);
    }
    // (wide node index, binary node it covers)
    let mut stack = vec![(0usize, 0usize)];
    let mut kids = Vec::with_capacity(WIDTH);
    while let Some((wi, bi)) = stack.pop() {
        open(nodes, bi, &mut kids);
        let mut w = WideNode::EMPTY;
        let mut pending = Vec::new();
        for (k, &c) in kids.iter().enumerate() {
            let n = &nodes[c];
            for a in 0..3 {
                w.b[a][k] = n.bmin[a];
                w.b[3 + a][k] = n.bmax[a];
            }
            if n.count > 0 {
                w.child[k] = blocks.len() as u32;
                w.count[k] = n.count;
                push_blocks(bvh, n.first as usize, n.count as usize, &mut blocks, &mut block_first);
            } else {
                w.child[k] = wide.len() as u32;
                wide.push(WideNode::EMPTY);
                pending.push((w.child[k] as usize, c));
            }
        }
        wide[wi] = w;
        // Depth-first, first child on top of the stack.
        stack.extend(pending.into_iter().rev());
    }
    (wide, blocks, block_first)
}
