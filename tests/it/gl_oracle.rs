//! OpenGL's own fixed-function lighting as the oracle of Gouraud shading:
//! `tests/gl_oracle/run.sh` renders open meshes under point, spot and directional lights
//! with Mesa's OSMesa (glLightfv, glMaterialfv, glLightModeli, GL_SMOOTH) and with the
//! CPU backend, in all four GL_LIGHT_MODEL_LOCAL_VIEWER × GL_LIGHT_MODEL_TWO_SIDE
//! settings, and requires the interior pixels (silhouettes and front/back seams left out)
//! to agree within 2/255. The two known differences (vertex colours clamped before
//! interpolation, front faces by winding) must disappear when OpenGL is told to behave
//! as Specula does. Without OSMesa the test says SKIPPED loudly; under CI it fails.

use std::process::Command;

#[test]
fn gouraud_shading_agrees_with_opengl_fixed_function_lighting() {
    let out = crate::common::scratch_dir("gl-oracle");
    let output = Command::new("tests/gl_oracle/run.sh")
        .env("SPECULA", env!("CARGO_BIN_EXE_specula"))
        .env("GL_ORACLE_OUT", &out)
        .output()
        .expect("run tests/gl_oracle/run.sh");
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    match output.status.code() {
        Some(0) => eprintln!("{report}"),
        Some(77) if std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: OpenGL oracle not run, OSMesa is missing: {report} ***\n");
        }
        Some(77) => panic!("CI needs OSMesa (.ci/install-deps installs it): {report}"),
        _ => panic!(
            "OpenGL and Specula disagree (images in {}):\n{report}",
            out.display()
        ),
    }
}
