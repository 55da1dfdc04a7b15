//! The table `specula bench` prints, and the comparison of earlier runs.

use std::path::Path;

use super::{BenchBackend, BenchReport, BenchRow, SCHEMA, SCHEMA_VERSION};

/// The table `specula bench` prints.
pub fn format_table(rows: &[BenchRow]) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "{:<28} {:<4} {:<8} {:>9} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6} {:>8} {:>9}\n",
        "scene",
        "back",
        "workload",
        "rays",
        "bvh s",
        "median s",
        "min s",
        "max s",
        "wall s",
        "Mrays/s",
        "hit %",
        "RSS MiB",
        "dev MiB"
    ));
    for r in rows {
        let name = Path::new(&r.scene)
            .file_stem()
            .map_or(r.scene.clone(), |s| s.to_string_lossy().into_owned());
        out.push_str(&format!(
            "{:<28} {:<4} {:<8} {:>9} {:>7.3} {:>9.4} {:>9.4} {:>9.4} {:>9} {:>9.2} {:>6.1} {:>8.0} {:>9}\n",
            truncate(&name, 28),
            match r.backend {
                BenchBackend::Cpu => "cpu",
                BenchBackend::Gpu => "gpu",
            },
            r.workload.name(),
            r.rays,
            r.bvh_build_seconds,
            r.median_seconds,
            r.min_seconds,
            r.max_seconds,
            r.wall_median_seconds.map_or("-".to_string(), |w| format!("{w:.4}")),
            r.mrays_per_second,
            100.0 * r.hit_rate,
            r.peak_rss_bytes as f64 / (1 << 20) as f64,
            r.device_bytes
                .map_or("-".to_string(), |b| format!("{:.1}", b as f64 / (1 << 20) as f64)),
        ));
    }
    out
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n).collect()
    }
}

/// Whether two rows measure the same thing: scene, backend, workload and frame size.
fn same_row(a: &BenchRow, b: &BenchRow) -> bool {
    a.scene == b.scene
        && a.backend == b.backend
        && a.workload == b.workload
        && (a.width, a.height) == (b.width, b.height)
}

/// [`same_row`] with the same BVH preset and ray count: runs of one measurement.
fn same_measurement(a: &BenchRow, b: &BenchRow) -> bool {
    same_row(a, b) && a.bvh_preset == b.bvh_preset && a.rays == b.rays
}

/// The best of several runs of the same benchmark: for each row, the run with the most
/// Mrays/s, its `min_seconds` the fastest single pass of all the runs. On a machine whose
/// speed drifts, comparing the best of runs that alternate between two builds says more
/// than one run of each. Rows of another BVH preset or ray count are another measurement
/// and stay apart.
pub fn best_of(reports: Vec<BenchReport>) -> BenchReport {
    let mut best: Vec<BenchRow> = Vec::new();
    for row in reports.into_iter().flat_map(|r| r.rows) {
        match best.iter_mut().find(|b| same_measurement(b, &row)) {
            Some(b) => {
                let fastest = b.min_seconds.min(row.min_seconds);
                if b.mrays_per_second < row.mrays_per_second {
                    *b = row;
                }
                b.min_seconds = fastest;
            }
            None => best.push(row),
        }
    }
    BenchReport {
        schema: SCHEMA.to_string(),
        version: SCHEMA_VERSION,
        rows: best,
    }
}

/// Ratios new/old of Mrays/s (from the median times), and of the fastest passes' speeds,
/// for rows present in both reports: the old row of the same preset and ray count where
/// there is one, else the first of the same scene, backend, workload and size (so that two
/// presets can be compared). The fastest pass is the one least disturbed by whatever else
/// the machine runs; where it and the median disagree, the machine was noisy.
pub fn format_comparison(old: &BenchReport, new: &BenchReport) -> String {
    let mut out = format!(
        "{:<28} {:<4} {:<8} {:>11} {:>11} {:>8} {:>11}\n",
        "scene", "back", "workload", "old Mrays/s", "new Mrays/s", "speedup", "min speedup"
    );
    // Rows of two presets compared say so at the end of the line.
    let presets = |o: &BenchRow, n: &BenchRow| {
        if o.bvh_preset == n.bvh_preset {
            String::new()
        } else {
            format!("  {} -> {}", o.bvh_preset, n.bvh_preset)
        }
    };
    for n in &new.rows {
        let matching = old.rows.iter().find(|o| same_measurement(o, n));
        let Some(o) = matching.or_else(|| old.rows.iter().find(|o| same_row(o, n))) else {
            continue;
        };
        let name = Path::new(&n.scene)
            .file_stem()
            .map_or(n.scene.clone(), |s| s.to_string_lossy().into_owned());
        out.push_str(&format!(
            "{:<28} {:<4} {:<8} {:>11.2} {:>11.2} {:>7.2}x {:>10.2}x{}\n",
            truncate(&name, 28),
            format!("{:?}", n.backend).to_lowercase(),
            n.workload.name(),
            o.mrays_per_second,
            n.mrays_per_second,
            n.mrays_per_second / o.mrays_per_second.max(1e-12),
            (n.rays as f64 / n.min_seconds.max(1e-12)) / (o.rays as f64 / o.min_seconds.max(1e-12)),
            presets(o, n),
        ));
    }
    out
}
