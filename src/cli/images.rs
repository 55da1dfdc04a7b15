//! `specula diff` and `specula merge`: images compared, and pieces of a frame put
//! together.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;

use specula::{image_io, tiles};

/// `specula diff`: its own exit codes, 2 for anything that stops the comparison.
pub(super) fn diff(
    a: &Path,
    b: &Path,
    heatmap: Option<&Path>,
    threshold: f64,
    allow: f64,
    json: bool,
) -> ExitCode {
    let fail = |message: String| {
        eprintln!("error: {message}");
        ExitCode::from(2)
    };
    if let Some(Err(e)) = heatmap.map(image_io::require_png_extension) {
        return fail(e.to_string());
    }
    if !(threshold >= 0.0 && (0.0..=1.0).contains(&allow)) {
        return fail(format!(
            "--threshold {threshold} must be at least 0 and --allow {allow} between 0 and 1"
        ));
    }
    let (wa, ha, pa) = match image_io::read_rgb_f32(a) {
        Ok(i) => i,
        Err(e) => return fail(e.to_string()),
    };
    let (wb, hb, pb) = match image_io::read_rgb_f32(b) {
        Ok(i) => i,
        Err(e) => return fail(e.to_string()),
    };
    if (wa, ha) != (wb, hb) {
        return fail(format!(
            "{} is {wa}x{ha} but {} is {wb}x{hb}",
            a.display(),
            b.display()
        ));
    }
    let report = specula::compare::diff_rgb(&pa, &pb, wa, ha, threshold);
    let within = report.fraction_over <= allow;
    if json {
        let summary = serde_json::json!({
            "a": a.display().to_string(),
            "b": b.display().to_string(),
            "width": wa,
            "height": ha,
            // Levels of 255, to a millionth (8-bit images differ by whole levels).
            "max_difference": (report.max_difference * 1e6).round() / 1e6,
            "threshold": threshold,
            "pixels_over": report.pixels_over,
            "fraction_over": report.fraction_over,
            "allow": allow,
            "within_allowance": within,
            "rmse": report.rmse,
            // Infinite for identical images, which JSON cannot hold.
            "psnr_db": report.psnr_db.is_finite().then_some(report.psnr_db),
        });
        outln!("{summary}");
    } else {
        outln!("max difference: {:.3}/255", report.max_difference);
        outln!(
            "over {threshold}/255: {} pixels ({:.4}%)",
            report.pixels_over,
            100.0 * report.fraction_over
        );
        outln!("RMSE: {:.4}/255", report.rmse);
        outln!("PSNR: {:.2} dB", report.psnr_db);
    }
    if let Some(path) = heatmap {
        let rgb = specula::compare::heatmap(&report, threshold, &pa);
        if let Err(e) = image_io::write_rgb8_png(path, wa, ha, &rgb) {
            return fail(e.to_string());
        }
    }
    if within {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// `specula merge`: every piece is read and checked, and each bad one reported on a line
/// of its own, the last as the command's error.
pub(super) fn merge(paths: &[PathBuf], output: &Path, json: bool) -> Result<()> {
    image_io::require_png_extension(output)?;
    let mut pieces = Vec::with_capacity(paths.len());
    let mut bad = Vec::new();
    for path in paths {
        match tiles::read_piece(path) {
            Ok(piece) => pieces.push((path.as_path(), piece)),
            Err(e) => bad.push(e),
        }
    }
    if let Some(last) = bad.pop() {
        for e in bad {
            eprintln!("error: {e}");
        }
        return Err(last.into());
    }
    tiles::merge(&pieces, output)?;
    eprintln!("{}: merged {} pieces", output.display(), pieces.len());
    if json {
        let summary = serde_json::json!({
            "output": output.display().to_string(),
            "pieces": paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        });
        outln!("{summary}");
    }
    Ok(())
}
