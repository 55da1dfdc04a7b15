//! The integration tests, one binary: the command line and the library's public API, a
//! module per area. (Tests that need the internals are unit tests beside the code.)

mod backends;
mod bad_input;
mod bench_compare;
mod bench_export;
mod cli;
mod common;
mod diff;
mod docs;
mod fuzz_regressions;
mod gl_oracle;
mod golden;
mod hostile;
mod hostile_outputs;
mod obj_ply;
mod outputs;
mod scene_loading;
mod scenes_in_code;
mod tiles;
mod watertight;
