//! Everything that crosses to the GPU, defined once: every `#[repr(C)]` struct the
//! kernels read or write, every constant and code they share with the host, the binding
//! table and the kernels' push constants.
//!
//! `build.rs` includes this module and writes from it the GLSL header `abi.glsl` that
//! every kernel includes ([`glsl`](self) in `src/abi/glsl.rs`, which only the build script
//! compiles): the structs field by field, a decoder for each array read through a texel
//! buffer, every constant as a `#define`, the specialization constants and every binding's
//! declaration. No file under `shaders/` spells any of them by hand, and a unit test
//! (`abi::layout_tests`) holds the Rust offsets to glslang's, read from the SPIR-V.
//!
//! Every struct follows std430 with its padding spelt out as named fields: each `vec3` is
//! followed by a scalar, so that it fills one 16-byte slot.

// The descriptions below (field lists, binding kinds, constant lists) are read by the
// GLSL generator that build.rs compiles, which the library does not: the library itself
// reads only part of them.
#![allow(dead_code)]

// The macros come first: the modules below use them.

/// Declares a struct that crosses to the GPU: `#[repr(C)]`, `Pod` and `Zeroable`, its
/// size asserted at compile time, and its fields described ([`GpuStruct::LAYOUT`]) for
/// the GLSL header and the layout test.
macro_rules! gpu_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident ($size:literal bytes) {
            $(
                $(#[$field_meta:meta])*
                pub $field:ident : $ty:ty
            ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty, )*
        }

        const _: () = assert!(
            size_of::<$name>() == $size,
            concat!(stringify!($name), " is not ", stringify!($size), " bytes")
        );

        impl $crate::abi::GpuStruct for $name {
            const LAYOUT: $crate::abi::StructLayout = $crate::abi::StructLayout {
                name: stringify!($name),
                size: $size,
                fields: &[$(
                    $crate::abi::Field {
                        name: stringify!($field),
                        ty: <$ty as $crate::abi::GlslType>::GLSL,
                        offset: ::core::mem::offset_of!($name, $field),
                    },
                )*],
            };
        }

        impl $crate::abi::GlslType for $name {
            const GLSL: $crate::abi::Glsl =
                $crate::abi::Glsl::Struct(&<$name as $crate::abi::GpuStruct>::LAYOUT);
        }

        impl<const N: usize> $crate::abi::GlslType for [$name; N] {
            const GLSL: $crate::abi::Glsl =
                $crate::abi::Glsl::StructArray(&<$name as $crate::abi::GpuStruct>::LAYOUT, N);
        }
    };
}

/// Declares `u32` constants the kernels share (a `#define` each in the GLSL header) and
/// the list `$list` of them.
macro_rules! gpu_constants {
    (
        $list:ident;
        $(
            $(#[$meta:meta])*
            pub const $name:ident : $ty:ty = $value:expr;
        )*
    ) => {
        $( $(#[$meta])* pub const $name: $ty = $value; )*

        /// The constants of this module, for the GLSL header.
        pub const $list: &[$crate::abi::Constant] = &[$(
            $crate::abi::Constant { name: stringify!($name), value: $name as u32 },
        )*];
    };
}

/// Declares an enum whose values cross to the GPU as `u32` codes: `PREFIX_VARIANT` in
/// GLSL (the variant's name in capitals, words split by `_`), `code()` and `from_code()`
/// in Rust.
macro_rules! gpu_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident ($prefix:literal) {
            $(
                $(#[$variant_meta:meta])*
                $variant:ident = $value:literal
            ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u32)]
        pub enum $name {
            $( $(#[$variant_meta])* $variant = $value, )*
        }

        #[allow(dead_code)]
        impl $name {
            /// Every value, in the order of their codes.
            pub const ALL: &'static [$name] = &[$($name::$variant),*];

            /// The code the kernels read and write.
            pub const fn code(self) -> u32 {
                self as u32
            }

            /// The value of a code the kernels wrote; `None` for no value's.
            pub const fn from_code(code: u32) -> Option<$name> {
                match code {
                    $( $value => Some($name::$variant), )*
                    _ => None,
                }
            }
        }

        impl $crate::abi::GpuEnum for $name {
            const PREFIX: &'static str = $prefix;
            const VARIANTS: &'static [(&'static str, u32)] = &[$((stringify!($variant), $value)),*];
        }
    };
}

pub mod bindings;
pub mod kernels;
pub mod scene;
pub mod trace;

#[cfg(test)]
mod layout_tests;

pub use bindings::*;
pub use kernels::*;
pub use scene::*;
pub use trace::*;

/// A struct that crosses to the GPU, described field by field (`gpu_struct!` makes
/// the description).
pub trait GpuStruct: bytemuck::Pod {
    const LAYOUT: StructLayout;
}

/// An enum that crosses to the GPU as codes (`gpu_enum!` makes the description).
pub trait GpuEnum {
    /// The GLSL names' prefix, without its `_`.
    const PREFIX: &'static str;
    /// `(Rust variant name, code)` of every variant.
    const VARIANTS: &'static [(&'static str, u32)];
}

/// The GLSL type a field of a [`GpuStruct`] is declared with.
pub trait GlslType {
    const GLSL: Glsl;
}

/// What a field is in GLSL.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Glsl {
    Float,
    Uint,
    /// A specialization constant's `bool` ([`SpecBool`]).
    Bool,
    Vec3,
    Vec4,
    /// Eight bytes, as two words.
    Uvec2,
    /// `uint name[N]`.
    UintArray(usize),
    Struct(&'static StructLayout),
    StructArray(&'static StructLayout, usize),
}

impl Glsl {
    /// Bytes the field takes.
    pub const fn size(self) -> usize {
        match self {
            Glsl::Float | Glsl::Uint | Glsl::Bool => 4,
            Glsl::Uvec2 => 8,
            Glsl::Vec3 => 12,
            Glsl::Vec4 => 16,
            Glsl::UintArray(n) => 4 * n,
            Glsl::Struct(s) => s.size,
            Glsl::StructArray(s, n) => s.size * n,
        }
    }
}

impl GlslType for f32 {
    const GLSL: Glsl = Glsl::Float;
}

impl GlslType for u32 {
    const GLSL: Glsl = Glsl::Uint;
}

impl GlslType for [f32; 3] {
    const GLSL: Glsl = Glsl::Vec3;
}

impl GlslType for [f32; 4] {
    const GLSL: Glsl = Glsl::Vec4;
}

/// Four bytes packed in one word, read apart with shifts.
impl GlslType for [u8; 4] {
    const GLSL: Glsl = Glsl::Uint;
}

/// Eight bytes packed in two words.
impl GlslType for [u8; 8] {
    const GLSL: Glsl = Glsl::Uvec2;
}

impl<const N: usize> GlslType for [u32; N] {
    const GLSL: Glsl = Glsl::UintArray(N);
}

/// A `bool` specialization constant: Vulkan's `VkBool32`, 0 or 1.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SpecBool(pub u32);

impl From<bool> for SpecBool {
    fn from(value: bool) -> SpecBool {
        SpecBool(value as u32)
    }
}

impl GlslType for SpecBool {
    const GLSL: Glsl = Glsl::Bool;
}

/// One field of a [`GpuStruct`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    pub name: &'static str,
    pub ty: Glsl,
    /// Byte offset in the Rust struct (`offset_of!`).
    pub offset: usize,
}

/// A [`GpuStruct`]'s name, size and fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StructLayout {
    pub name: &'static str,
    pub size: usize,
    pub fields: &'static [Field],
}

/// A constant the kernels share, as the GLSL header defines it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Constant {
    pub name: &'static str,
    pub value: u32,
}

/// Every struct the GLSL header declares, each after those it contains.
pub const STRUCTS: &[StructLayout] = &[
    GpuWideNode::LAYOUT,
    GpuTriangle::LAYOUT,
    GpuTriangleIndices::LAYOUT,
    GpuVertex::LAYOUT,
    GpuMaterial::LAYOUT,
    GpuLight::LAYOUT,
    GpuSphere::LAYOUT,
    GpuPlane::LAYOUT,
    GpuTexture::LAYOUT,
    GpuMaterialMaps::LAYOUT,
    GpuTextureSlot::LAYOUT,
    GpuVertexAttributes::LAYOUT,
    GpuRay::LAYOUT,
    GpuRayHit::LAYOUT,
];

/// Every list of constants the GLSL header defines.
pub const CONSTANTS: &[&[Constant]] = &[SCENE_CONSTANTS, TRACE_CONSTANTS, KERNEL_CONSTANTS];

/// A `f32` constant both languages use, as GLSL gets it: its bits, so that it is the
/// same number exactly.
pub struct FloatConstant {
    pub name: &'static str,
    pub bits: u32,
}

/// Every float constant of the GLSL header.
pub const FLOAT_CONSTANTS: &[FloatConstant] = &[FloatConstant {
    name: "SLAB_FAR_SCALE",
    bits: SLAB_FAR_SCALE.to_bits(),
}];

/// The GLSL names and codes of every enum that crosses to the GPU: `(prefix, variants)`.
pub const ENUMS: &[(&str, &[(&str, u32)])] = &[
    enum_codes::<Binding>(),
    enum_codes::<HitKind>(),
    enum_codes::<Query>(),
    enum_codes::<TraceScheme>(),
    enum_codes::<Walk>(),
    enum_codes::<Aov>(),
];

const fn enum_codes<E: GpuEnum>() -> (&'static str, &'static [(&'static str, u32)]) {
    (E::PREFIX, E::VARIANTS)
}
