//! Ray queries: the rays and hits of the trace kernel, and the codes of what a ray hit
//! and of how the kernel walked it.

gpu_constants! {
    TRACE_CONSTANTS;

    /// Consecutive rays one invocation of the trace kernel walks the tree with as a packet
    /// ([`TraceScheme::Packets`]).
    pub const TRACE_PACKET: u32 = 4;
}

/// The slab test's far distance is multiplied by this, a few ulps above 1: rounding must
/// not move a box's far side in front of its near side where a hit lies on the box's
/// face (a vertex, an edge, a flat box), which would make the watertight triangle test's
/// hit unreachable (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013; Pharr, Jakob and
/// Humphreys, "Physically Based Rendering", 4th ed., 6.8.2).
pub const SLAB_FAR_SCALE: f32 = 1.000_000_8;

gpu_enum! {
    /// What a ray hit.
    pub enum HitKind ("HIT") {
        /// Nothing, within its limit.
        None = 0,
        /// A triangle of the tree.
        Triangle = 1,
        /// An analytic sphere.
        Sphere = 2,
        /// An infinite plane.
        Plane = 3,
    }
}

gpu_enum! {
    /// What a ray query asks.
    pub enum Query ("QUERY") {
        /// The nearest hit: its distance, kind and primitive.
        Closest = 0,
        /// Whether anything is hit at all (a shadow ray's question).
        Any = 1,
    }
}

gpu_enum! {
    /// How the trace kernel hands a list of rays to its invocations (`GpuTracePush::scheme`).
    pub enum TraceScheme ("TRACE_SCHEME") {
        /// Rays `i`, `i + n`, `i + 2n`, ... for invocation `i` of `n`, each taken as soon as
        /// its last is done.
        Refilled = 0,
        /// One ray an invocation.
        One = 1,
        /// `TRACE_PACKET` (4) consecutive rays an invocation, walking the tree together where
        /// they point into one octant, else one by one.
        Packets = 2,
    }
}

gpu_enum! {
    /// How a ray was walked (`GpuRayHit::walk`), which the tests check.
    pub enum Walk ("WALK") {
        /// By the CPU backend.
        Cpu = 0,
        /// Alone, by the trace kernel.
        Alone = 1,
        /// In a packet of `TRACE_PACKET` (4) rays.
        Packet = 2,
        /// By a refilled invocation.
        Refilled = 3,
    }
}

gpu_struct! {
    /// A ray for the trace kernel. Intersections count at `0 < t < t_max`.
    #[derive(Default)]
    pub struct GpuRay (32 bytes) {
        pub origin: [f32; 3],
        pub t_max: f32,
        /// Unit direction.
        pub direction: [f32; 3],
        pub _pad: u32,
    }
}

gpu_struct! {
    /// What the trace kernel found for one ray: `kind` is a [`HitKind`] code for closest
    /// hits, 1 (blocked) or 0 for any hits; `index` is a sphere's or plane's index, or a
    /// triangle's in scene order (`GpuTriangle::scene_index`); `walk` a [`Walk`] code.
    #[derive(Default)]
    pub struct GpuRayHit (16 bytes) {
        pub t: f32,
        pub kind: u32,
        pub index: u32,
        pub walk: u32,
    }
}
