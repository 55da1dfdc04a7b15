//! The CPU backend against oracles simpler than it: brute force over every triangle,
//! known answers of the lighting model, and images of scenes whose look is known.

mod aov;
mod area_lights;
mod brute_force;
mod known_answers;
mod materials;
mod packets;
mod polygon;
mod textures;
mod whitted;
