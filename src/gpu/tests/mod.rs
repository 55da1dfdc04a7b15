//! The GPU backend against the CPU reference and the bytes it uploads: images and ray
//! hits within the stated bar, the decoders read back, and the device's limits met.

mod limits;
mod loaders;
mod random_scenes;
mod trace;
mod vs_cpu;
