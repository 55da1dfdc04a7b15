//! The one place obvhs is called: build a binary BVH over every triangle of the scene and
//! flatten it into our own [`GpuBvhNode`] array, with the triangles gathered in leaf order;
//! and the nodes put on the grid the GPU reads them from ([`GpuNode`]).

use std::time::{Duration, Instant};

use bytemuck::TransparentWrapper;
use glam::Vec3;
use obvhs::aabb::Aabb;
use obvhs::bvh2::builder::{build_bvh2, build_bvh2_from_tris};
use obvhs::triangle::Triangle;
use obvhs::{Boundable, BvhBuildParams};

use crate::error::Error;
use crate::layout::{
    GpuBvhNode, GpuNode, MAX_BVH_DEPTH, NODE_COUNT_SHIFT, NODE_FIRST_LIMIT, NODE_GRID_CELLS,
};

/// obvhs's build presets, from fastest build to best traversal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BvhPreset {
    Fastest,
    /// The default: a million triangles in under half a second on two cores, with
    /// traversal within about 10% of `Fast`.
    #[default]
    VeryFast,
    Fast,
    Medium,
    Slow,
    VerySlow,
}

impl BvhPreset {
    pub const ALL: [BvhPreset; 6] = [
        BvhPreset::Fastest,
        BvhPreset::VeryFast,
        BvhPreset::Fast,
        BvhPreset::Medium,
        BvhPreset::Slow,
        BvhPreset::VerySlow,
    ];

    fn params(self) -> BvhBuildParams {
        match self {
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
    pub nodes: Vec<GpuBvhNode>,
    /// For each triangle slot a leaf refers to, the index of the input triangle. With
    /// spatial splits (the slow presets) one triangle may fill several slots.
    pub primitive_order: Vec<u32>,
    /// Number of inner nodes on the longest root-to-leaf path: the traversal stack size.
    pub depth: u32,
    /// Wall time of the build and the flattening.
    pub build_time: Duration,
}

/// Builds the BVH of `triangles` (positions, world space) with `preset`.
pub fn build(triangles: &[[Vec3; 3]], preset: BvhPreset) -> Result<FlatBvh, Error> {
    let start = Instant::now();
    if triangles.is_empty() {
        return Ok(FlatBvh::default());
    }
    let params = preset.params();
    let bvh = if params.pre_split {
        // Spatial splits clip the triangles themselves.
        let tris: Vec<Triangle> = triangles
            .iter()
            .map(|t| Triangle {
                v0: t[0].into(),
                v1: t[1].into(),
                v2: t[2].into(),
            })
            .collect();
        build_bvh2_from_tris(&tris, params, &mut Duration::default())
    } else {
        // Only the boxes matter: build from the positions in place, without a copy.
        build_bvh2(
            TriangleBox::wrap_slice(triangles),
            params,
            &mut Duration::default(),
        )
    };

    let nodes: Vec<GpuBvhNode> = bvh
        .nodes
        .iter()
        .map(|n| GpuBvhNode {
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
        build_time: start.elapsed(),
    })
}

/// The largest number of inner nodes on a root-to-leaf path.
fn inner_depth(nodes: &[GpuBvhNode]) -> u32 {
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

/// The grid of the GPU nodes of a tree with root `root`: its origin and cell size. The
/// root spans two cells fewer than the grid, so that a box rounded outward by a cell
/// past its rounding still fits on it without clamping at the top; at the bottom the
/// clamp is at the origin, below every box.
pub fn node_grid(root: &GpuBvhNode) -> ([f32; 3], [f32; 3]) {
    let origin = Vec3::from(root.aabb_min);
    let extent = Vec3::from(root.aabb_max) - origin;
    // A flat axis still gets a positive cell, so that no division is by zero.
    let cell = (extent / (NODE_GRID_CELLS - 2.0)).max(Vec3::splat(f32::MIN_POSITIVE));
    (origin.into(), cell.into())
}

/// `node` on the grid `(origin, cell)` of its tree's root ([`node_grid`]), its box rounded
/// outward and one cell more, so that it holds the exact box whatever the rounding. Its
/// `count` must be at most `NODE_MAX_COUNT` and its `first` below [`NODE_FIRST_LIMIT`]
/// (the GPU backend checks both first).
pub fn quantize_node(node: &GpuBvhNode, (origin, cell): ([f32; 3], [f32; 3])) -> GpuNode {
    let (origin, cell) = (Vec3::from(origin), Vec3::from(cell));
    let lo = ((Vec3::from(node.aabb_min) - origin) / cell).floor() - Vec3::ONE;
    let hi = ((Vec3::from(node.aabb_max) - origin) / cell).ceil() + Vec3::ONE;
    let q = |v: f32| v.clamp(0.0, NODE_GRID_CELLS) as u32;
    GpuNode {
        corners: [
            q(lo.x) | q(lo.y) << 16,
            q(lo.z) | q(hi.x) << 16,
            q(hi.y) | q(hi.z) << 16,
        ],
        first_count: node.first | node.count << NODE_COUNT_SHIFT,
    }
}

/// The box, first and count the GPU's `load_node` reads from `node` (its arithmetic, in
/// the same order).
pub fn dequantize_node(node: &GpuNode, (origin, cell): ([f32; 3], [f32; 3])) -> GpuBvhNode {
    let [a, b, c] = node.corners;
    let half = |w: u32, high: bool| (if high { w >> 16 } else { w & 0xffff }) as f32;
    let lo = Vec3::new(half(a, false), half(a, true), half(b, false));
    let hi = Vec3::new(half(b, true), half(c, false), half(c, true));
    let (origin, cell) = (Vec3::from(origin), Vec3::from(cell));
    GpuBvhNode {
        aabb_min: (origin + lo * cell).into(),
        first: node.first_count & (NODE_FIRST_LIMIT - 1),
        aabb_max: (origin + hi * cell).into(),
        count: node.first_count >> NODE_COUNT_SHIFT,
    }
}
