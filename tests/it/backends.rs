//! Which backend `specula render` takes: `auto` and `gpu` with and without a device.

use specula::gpu::ContextOptions;

/// The binary with no Vulkan driver to find.
fn specula_without_driver(args: &[&str]) -> std::process::Output {
    crate::common::specula_command()
        .args(args)
        .current_dir(crate::common::scratch_dir("nodevice"))
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap()
}

#[test]
fn without_a_device_gpu_fails_in_one_line_and_auto_falls_back() {
    let out = specula_without_driver(&["render", "--backend", "gpu", "-o", "gpu.png"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: Vulkan:"), "{stderr}");

    let out = specula_without_driver(&[
        "render", "--width", "32", "--height", "24", "-o", "auto.png",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("warning: rendering on the CPU"), "{stderr}");
    assert!(stderr.contains("cpu"), "{stderr}");
}

/// `auto` renders on a hardware GPU when there is one and on the CPU backend when the
/// only Vulkan devices run on the processor; `--backend gpu` still uses such a device.
#[test]
fn auto_prefers_a_hardware_gpu_and_otherwise_the_cpu_backend() {
    let Some(renderer) =
        crate::common::gpu_renderer(&ContextOptions::default(), "the auto backend test")
    else {
        return;
    };
    let preferred_is_cpu = renderer.context().info.is_cpu();
    drop(renderer);
    let dir = crate::common::scratch_dir("auto");
    let run = |backend: &str| {
        let output = format!("{backend}.png");
        let out = crate::common::specula_in(
            &dir,
            &[
                "render",
                "--width",
                "32",
                "--height",
                "24",
                "--backend",
                backend,
                "-o",
                &output,
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{backend}: {stderr}");
        assert!(!stderr.contains("warning"), "{backend}: {stderr}");
        stderr
    };
    let auto = run("auto");
    let expected = if preferred_is_cpu {
        ", cpu ("
    } else {
        ", gpu ("
    };
    assert!(
        auto.contains(expected),
        "auto, expected {expected:?}: {auto}"
    );
    assert!(run("gpu").contains(", gpu ("), "--backend gpu");
}
