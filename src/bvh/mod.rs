//! The one place obvhs builds: a binary BVH over every triangle of the scene, flattened
//! into our own [`BvhNode`] array with the triangles gathered in leaf order, for the
//! CPU; and from the same build, before its leaves are collapsed, the compressed
//! eight-wide tree the GPU traverses ([`GpuWideNode`], collapsed in [`wide`]).

pub mod eight;
mod median;
pub mod wide;

#[cfg(test)]
mod tests;

use std::time::{Duration, Instant};

use bytemuck::TransparentWrapper;
use glam::Vec3;
use obvhs::aabb::Aabb;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::leaf_collapser::collapse;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ploc::PlocBuilder;
use obvhs::triangle::Triangle;
use obvhs::{Boundable, BvhBuildParams};

use crate::abi::GpuWideNode;
use crate::error::Error;

/// Deepest binary BVH the CPU traversals accept: their stacks are fixed arrays of this
/// size (the GPU's stack is sized from the wide tree's real depth).
pub const MAX_BVH_DEPTH: usize = 256;

/// One node of the binary BVH, 32 bytes.
///
/// An inner node has `count == 0` and its two children at `nodes[first]` and
/// `nodes[first + 1]`; a leaf holds `count` triangles starting at `triangles[first]`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BvhNode {
    pub aabb_min: [f32; 3],
    pub first: u32,
    pub aabb_max: [f32; 3],
    pub count: u32,
}

/// Most triangles a leaf child of a wide node holds (its count is three bits of unary).
const WIDE_LEAF_TRIANGLES: u32 = 3;

/// Scenes with fewer triangles than this get [`BvhPreset::Fast`] from [`BvhPreset::Auto`],
/// larger ones [`BvhPreset::VeryFast`].
pub const AUTO_FAST_BELOW: usize = 1 << 19;

/// obvhs's build presets, from fastest build to best traversal, and the default that
/// picks one of them by the scene's size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BvhPreset {
    /// The default: `fast` below half a million triangles (2^19), where its tree costs
    /// little more to build than `very-fast`'s and traces faster; `very-fast` from there,
    /// where the build's time starts to show in a render's (docs/performance.md).
    #[default]
    Auto,
    Fastest,
    VeryFast,
    Fast,
    Medium,
    Slow,
    VerySlow,
}

impl BvhPreset {
    /// Every preset but `Auto` (which stands for `Fast` or `VeryFast`), from the fastest
    /// build to the best tree.
    pub const ALL: [BvhPreset; 6] = [
        BvhPreset::Fastest,
        BvhPreset::VeryFast,
        BvhPreset::Fast,
        BvhPreset::Medium,
        BvhPreset::Slow,
        BvhPreset::VerySlow,
    ];

    /// The preset a scene of `triangles` triangles is built with: `Auto` resolved, any
    /// other preset itself.
    pub fn resolve(self, triangles: usize) -> BvhPreset {
        match self {
            BvhPreset::Auto if triangles < AUTO_FAST_BELOW => BvhPreset::Fast,
            BvhPreset::Auto => BvhPreset::VeryFast,
            preset => preset,
        }
    }

    fn params(self) -> BvhBuildParams {
        match self {
            BvhPreset::Auto => unreachable!("`build` resolves `Auto` first"),
            BvhPreset::Fastest => BvhBuildParams::fastest_build(),
            BvhPreset::VeryFast => BvhBuildParams::very_fast_build(),
            BvhPreset::Fast => BvhBuildParams::fast_build(),
            BvhPreset::Medium => BvhBuildParams::medium_build(),
            BvhPreset::Slow => BvhBuildParams::slow_build(),
            BvhPreset::VerySlow => BvhBuildParams::very_slow_build(),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            BvhPreset::Auto => "auto",
            BvhPreset::Fastest => "fastest",
            BvhPreset::VeryFast => "very-fast",
            BvhPreset::Fast => "fast",
            BvhPreset::Medium => "medium",
            BvhPreset::Slow => "slow",
            BvhPreset::VerySlow => "very-slow",
        }
    }
}

/// A triangle's positions seen as the primitive obvhs boxes.
#[derive(bytemuck::TransparentWrapper)]
#[repr(transparent)]
struct TriangleBox([Vec3; 3]);

impl Boundable for TriangleBox {
    fn aabb(&self) -> Aabb {
        let [a, b, c] = self.0;
        Aabb::new(a.min(b).min(c).into(), a.max(b).max(c).into())
    }
}

/// A flattened BVH over a triangle list.
#[derive(Clone, Debug, Default)]
pub struct FlatBvh {
    /// `nodes[0]` is the root; empty when there are no triangles.
    pub nodes: Vec<BvhNode>,
    /// For each triangle slot a leaf refers to, the index of the input triangle. With
    /// spatial splits (the slow presets) one triangle may fill several slots.
    pub primitive_order: Vec<u32>,
    /// Number of inner nodes on the longest root-to-leaf path: the traversal stack size.
    pub depth: u32,
    /// The GPU's tree over the same triangles.
    pub wide: WideBvh,
    /// Wall time of the binary tree's build and flattening.
    pub build_time: Duration,
    /// Wall time of the wide tree beyond the binary one (zero without one): its
    /// collapse from the binary build ([`wide::collapse`]), or with spatial splits (the
    /// slow presets) obvhs's own build and conversion and its flattening.
    pub wide_time: Duration,
}

/// A compressed eight-wide BVH: nodes, `nodes[0]` the root, and the input triangle of each
/// slot its leaves refer to.
#[derive(Clone, Debug, Default)]
pub struct WideBvh {
    pub nodes: Vec<GpuWideNode>,
    pub primitive_order: Vec<u32>,
    /// Node groups the GPU's traversal stack must hold: the tree's depth.
    pub depth: u32,
}

/// Builds the BVH of `triangles` (positions, world space) with `preset` (resolved by the
/// triangle count, [`BvhPreset::resolve`]), and where `wide`
/// is set the GPU's wide tree (collapsed from the same build, [`wide::collapse`]).
pub fn build(triangles: &[[Vec3; 3]], preset: BvhPreset, wide: bool) -> Result<FlatBvh, Error> {
    let start = Instant::now();
    if triangles.is_empty() {
        return Ok(FlatBvh::default());
    }
    let params = preset.resolve(triangles.len()).params();
    let quality_tree = if params.pre_split {
        // Spatial splits clip the triangles themselves, in each of the two builds.
        let tris: Vec<Triangle> = triangles
            .iter()
            .map(|t| Triangle {
                v0: t[0].into(),
                v1: t[1].into(),
                v2: t[2].into(),
            })
            .collect();
        let bvh = build_bvh2_from_tris(&tris, params, &mut Duration::default());
        (median::depth(&bvh) <= MAX_BVH_DEPTH).then(|| {
            let wide_params = BvhBuildParams {
                max_prims_per_leaf: WIDE_LEAF_TRIANGLES,
                ..params
            };
            let wide_tree = wide.then(|| {
                timed_wide(|| {
                    wide_bvh(build_cwbvh_from_tris(
                        &tris,
                        wide_params,
                        &mut Duration::default(),
                    ))
                })
            });
            (bvh, wide_tree)
        })
    } else {
        // obvhs's build_bvh2, with the wide tree converted from its binary tree of one
        // triangle a leaf before the leaves are collapsed. Only the boxes matter: it
        // builds from the positions in place, without a copy.
        let boxes = TriangleBox::wrap_slice(triangles);
        let mut bvh = PlocBuilder::with_capacity(boxes.len()).build(
            params.ploc_search_distance,
            boxes,
            (0..boxes.len() as u32).collect::<Vec<_>>(),
            params.sort_precision,
            params.search_depth_threshold,
        );
        (median::depth(&bvh) <= MAX_BVH_DEPTH).then(|| {
            let mut reinsertion = ReinsertionOptimizer::default();
            reinsertion.run(&mut bvh, params.reinsertion_batch_ratio, None);
            let wide_tree = wide.then(|| timed_wide(|| wide::collapse(&bvh, WIDE_LEAF_TRIANGLES)));
            collapse(
                &mut bvh,
                params.max_prims_per_leaf.clamp(1, 255),
                params.collapse_traversal_cost,
            );
            reinsertion.run(
                &mut bvh,
                params.reinsertion_batch_ratio
                    * params.post_collapse_reinsertion_batch_ratio_multiplier,
                None,
            );
            (bvh, wide_tree)
        })
    };
    // A chain too deep to traverse (copies the builders cannot separate): the median
    // split's tree instead, collapsed alike but not reinserted, which could chain it again.
    let (bvh, wide_tree) = quality_tree.unwrap_or_else(|| {
        let mut bvh = median::median_split(triangles);
        let wide_tree = wide.then(|| timed_wide(|| wide::collapse(&bvh, WIDE_LEAF_TRIANGLES)));
        collapse(
            &mut bvh,
            params.max_prims_per_leaf.clamp(1, 255),
            params.collapse_traversal_cost,
        );
        (bvh, wide_tree)
    });
    let (wide, wide_time) = wide_tree.unwrap_or_default();

    let nodes: Vec<BvhNode> = bvh
        .nodes
        .iter()
        .map(|n| BvhNode {
            aabb_min: n.aabb.min.into(),
            first: n.first_index,
            aabb_max: n.aabb.max.into(),
            count: n.prim_count,
        })
        .collect();
    let depth = inner_depth(&nodes);
    if depth as usize > MAX_BVH_DEPTH {
        return Err(Error::Parameter(format!(
            "the BVH is {depth} levels deep, more than the {MAX_BVH_DEPTH} traversal supports"
        )));
    }
    Ok(FlatBvh {
        nodes,
        primitive_order: bvh.primitive_indices,
        depth,
        wide,
        build_time: start.elapsed().saturating_sub(wide_time),
        wide_time,
    })
}

/// The wide tree `build` makes, and its wall time.
fn timed_wide(build: impl FnOnce() -> WideBvh) -> (WideBvh, Duration) {
    let start = Instant::now();
    let tree = build();
    (tree, start.elapsed())
}

/// obvhs's wide tree (which the presets with spatial splits build themselves) in our
/// layout, with its depth.
fn wide_bvh(cwbvh: CwBvh) -> WideBvh {
    let nodes: Vec<GpuWideNode> = cwbvh
        .nodes
        .iter()
        .map(|n| GpuWideNode {
            p: n.p.into(),
            e_imask: [n.e[0], n.e[1], n.e[2], n.imask],
            child_base: n.child_base_idx,
            primitive_base: n.primitive_base_idx,
            meta: n.child_meta,
            min_x: n.child_min_x,
            max_x: n.child_max_x,
            min_y: n.child_min_y,
            max_y: n.child_max_y,
            min_z: n.child_min_z,
            max_z: n.child_max_z,
        })
        .collect();
    let depth = wide_depth(&nodes);
    WideBvh {
        nodes,
        primitive_order: cwbvh.primitive_indices,
        depth,
    }
}

/// The number of nodes on the longest root-to-leaf path of a wide tree.
fn wide_depth(nodes: &[GpuWideNode]) -> u32 {
    let mut deepest = 0;
    let mut stack = vec![(0u32, 1u32)];
    while let Some((index, depth)) = stack.pop() {
        deepest = deepest.max(depth);
        let node = &nodes[index as usize];
        for k in 0..node.e_imask[3].count_ones() {
            stack.push((node.child_base + k, depth + 1));
        }
    }
    deepest
}

/// The largest number of inner nodes on a root-to-leaf path.
fn inner_depth(nodes: &[BvhNode]) -> u32 {
    let mut deepest = 0;
    let mut stack = vec![(0u32, 0u32)];
    while let Some((index, depth)) = stack.pop() {
        let node = &nodes[index as usize];
        if node.count == 0 {
            stack.push((node.first, depth + 1));
            stack.push((node.first + 1, depth + 1));
        } else {
            deepest = deepest.max(depth);
        }
    }
    deepest
}
