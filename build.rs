//! Compiles `shaders/*.comp` to SPIR-V with shaderc (glslang), handing it every constant of
//! `src/layout.rs` as a macro definition. A GLSL error fails the build with glslang's
//! message and line.

use std::path::{Path, PathBuf};

#[path = "src/layout.rs"]
#[allow(dead_code)]
mod layout;

/// Entry points: (source in shaders/, SPIR-V name in OUT_DIR). Each is compiled twice:
/// reading the scene's arrays through storage texel buffers (`STORAGE_TEXELS` defined,
/// into `<name>.spv`) and through uniform texel buffers (into
/// `<name>-uniform-texels.spv`), for devices with too few storage image descriptors
/// (`gpu::pipeline::TexelBuffers`).
///
/// They are compiled without spirv-opt: the driver's compiler optimises anyway, and on
/// lavapipe the optimised SPIR-V of the render kernel ran 1.6 times slower (0.64 s
/// against 0.41 s for a 1920×1080 frame of a sphere and a plane). Unoptimised SPIR-V
/// also keeps every name, which tests/layout.rs reads struct offsets by.
const SHADERS: &[(&str, &str)] = &[
    ("render.comp", "render.spv"),
    ("vertex.comp", "vertex.spv"),
    ("trace.comp", "trace.spv"),
    ("layout.comp", "layout.spv"),
];

fn main() {
    let shader_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=src/layout.rs");
    println!("cargo:rerun-if-changed=shaders");
    let mut sources: Vec<_> = std::fs::read_dir(&shader_dir)
        .expect("shaders/ exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    sources.sort();
    for source in &sources {
        println!("cargo:rerun-if-changed={}", source.display());
    }

    let compiler = shaderc::Compiler::new().expect("shaderc initialises");
    let variants = [(true, ""), (false, "-uniform-texels")];
    for (&(source_name, spv_name), (storage_texels, suffix)) in SHADERS
        .iter()
        .flat_map(|shader| variants.iter().map(move |v| (shader, *v)))
    {
        let spv_name = spv_name.replace(".spv", &format!("{suffix}.spv"));
        let path = shader_dir.join(source_name);
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut options = shaderc::CompileOptions::new().expect("shaderc options");
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_1 as u32,
        );
        options.set_source_language(shaderc::SourceLanguage::GLSL);
        options.set_optimization_level(shaderc::OptimizationLevel::Zero);
        for (name, value) in layout::shader_defines() {
            options.add_macro_definition(name, Some(&value));
        }
        if storage_texels {
            options.add_macro_definition("STORAGE_TEXELS", None);
        }
        let include_dir = shader_dir.clone();
        options.set_include_callback(move |requested, _kind, _from, _depth| {
            let path = include_dir.join(requested);
            std::fs::read_to_string(&path)
                .map(|content| shaderc::ResolvedInclude {
                    resolved_name: path.display().to_string(),
                    content,
                })
                .map_err(|e| format!("{}: {e}", path.display()))
        });
        let artifact = compiler.compile_into_spirv(
            &text,
            shaderc::ShaderKind::Compute,
            &path.display().to_string(),
            "main",
            Some(&options),
        );
        match artifact {
            Ok(artifact) => {
                if artifact.get_num_warnings() > 0 {
                    println!(
                        "cargo:warning={}",
                        artifact.get_warning_messages().replace('\n', " | ")
                    );
                }
                std::fs::write(out_dir.join(spv_name), artifact.as_binary_u8())
                    .expect("OUT_DIR is writable");
            }
            Err(e) => {
                eprintln!("GLSL compile error in {source_name}:\n{e}");
                std::process::exit(1);
            }
        }
    }
}
