//! `specula bench --compare` on reports with known figures: each side's best run per
//! row, the ratio of the two, and the ratio of the fastest passes.

use std::path::Path;

use specula::bench::{BenchBackend, BenchReport, BenchRow, SCHEMA, SCHEMA_VERSION, Workload};

fn row(scene: &str, workload: Workload, mrays: f64) -> BenchRow {
    BenchRow {
        scene: scene.to_string(),
        backend: BenchBackend::Cpu,
        workload,
        device: "test".to_string(),
        driver: "test".to_string(),
        width: 64,
        height: 32,
        triangles: 1,
        rays: 2048,
        bvh_preset: "very-fast".to_string(),
        bvh_build_seconds: 0.0,
        median_seconds: 2048.0 / (mrays * 1e6),
        // The fastest pass a tenth quicker than the median.
        min_seconds: 0.9 * 2048.0 / (mrays * 1e6),
        max_seconds: 0.0,
        wall_median_seconds: None,
        mrays_per_second: mrays,
        hit_rate: 0.5,
        peak_rss_bytes: 0,
        device_bytes: None,
    }
}

fn report(rows: Vec<BenchRow>) -> BenchReport {
    BenchReport {
        schema: SCHEMA.to_string(),
        version: SCHEMA_VERSION,
        rows,
    }
}

/// Writes a report of `rows` to `dir/name`.
fn write_report(dir: &Path, name: &str, rows: Vec<BenchRow>) {
    let json = serde_json::to_string(&report(rows)).unwrap();
    std::fs::write(dir.join(name), json).unwrap();
}

/// `specula bench --compare OLD NEW` in `dir`: its table, once it has succeeded.
fn compare(dir: &Path, old: &str, new: &str) -> String {
    let out = crate::common::specula_in(dir, &["bench", "--compare", old, new]);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The figures after the names on `workload`'s line of a `--compare` table.
fn figures<'a>(table: &'a str, workload: &str) -> Vec<&'a str> {
    table
        .lines()
        .find(|l| l.split_whitespace().nth(2) == Some(workload))
        .unwrap_or_else(|| panic!("no {workload} row in {table}"))
        .split_whitespace()
        .skip(3)
        .collect()
}

#[test]
fn each_side_takes_its_best_run_per_row() {
    let dir = crate::common::scratch_dir("bench-compare");
    // Each file's camera-ray and shadow-ray Mrays/s.
    let files = [
        ("old1.json", 10.0, 5.0),
        ("old2.json", 12.0, 4.0),
        ("new1.json", 18.0, 2.0),
        ("new2.json", 9.0, 10.0),
    ];
    for (name, primary, shadow) in files {
        let rows = vec![
            row("a", Workload::Primary, primary),
            row("a", Workload::Shadow, shadow),
        ];
        write_report(&dir, name, rows);
    }
    let stdout = compare(&dir, "old1.json,old2.json", "new1.json,new2.json");
    // Best old 12 against best new 18; best old 5 against best new 10.
    assert_eq!(
        figures(&stdout, "primary")[..3],
        ["12.00", "18.00", "1.50x"]
    );
    assert_eq!(figures(&stdout, "shadow")[..3], ["5.00", "10.00", "2.00x"]);
    // One file on a side is that file's rows.
    let stdout = compare(&dir, "old1.json", "new2.json");
    assert!(stdout.contains("0.90x"), "{stdout}");
}

#[test]
fn the_fastest_passes_are_compared_across_all_runs() {
    let dir = crate::common::scratch_dir("bench-compare-fastest");
    // (file, Mrays/s from the median, fastest pass in seconds)
    let files = [
        ("old1.json", 10.0, 4.0),
        ("old2.json", 8.0, 3.0),
        ("new1.json", 20.0, 2.5),
        ("new2.json", 12.0, 1.0),
    ];
    for (name, mrays, fastest) in files {
        let row = BenchRow {
            min_seconds: fastest,
            ..row("a", Workload::Random, mrays)
        };
        write_report(&dir, name, vec![row]);
    }
    let stdout = compare(&dir, "old1.json,old2.json", "new1.json,new2.json");
    // Medians: best 10 against best 20. Fastest passes: 3 s (old2) against 1 s (new2),
    // though neither is the run with the best median.
    assert_eq!(
        figures(&stdout, "random"),
        ["10.00", "20.00", "2.00x", "3.00x"]
    );
    assert!(stdout.contains("min speedup"), "{stdout}");

    // Runs of another ray count are compared by rays a second: twice the rays in the
    // same fastest pass is twice as fast.
    let row = |rays, mrays| BenchRow {
        rays,
        min_seconds: 1.0,
        ..row("a", Workload::Random, mrays)
    };
    write_report(&dir, "few.json", vec![row(2048, 10.0)]);
    write_report(&dir, "many.json", vec![row(4096, 15.0)]);
    let stdout = compare(&dir, "few.json", "many.json");
    assert!(
        stdout.contains("1.50x") && stdout.contains("2.00x"),
        "{stdout}"
    );
}

#[test]
fn runs_of_another_preset_are_another_measurement() {
    let dir = crate::common::scratch_dir("bench-compare-presets");
    let with_preset = |preset: &str, mrays| BenchRow {
        bvh_preset: preset.to_string(),
        ..row("a", Workload::Primary, mrays)
    };
    // The old side has a fast run of one preset and a slow run of another; the new side
    // has the second preset only.
    let files = [
        ("old1.json", with_preset("very-fast", 30.0)),
        ("old2.json", with_preset("medium", 20.0)),
        ("new.json", with_preset("medium", 25.0)),
        ("other.json", with_preset("fast", 40.0)),
    ];
    for (name, row) in files {
        write_report(&dir, name, vec![row]);
    }
    // The best of the old side is not taken across presets: medium 20 against medium 25.
    let stdout = compare(&dir, "old1.json,old2.json", "new.json");
    assert!(stdout.contains("1.25x"), "{stdout}");
    // A preset against another is still a comparison: very-fast 30 against fast 40.
    let stdout = compare(&dir, "old1.json", "other.json");
    assert!(stdout.contains("1.33x"), "{stdout}");
    // and says so.
    assert!(stdout.contains("very-fast -> fast"), "{stdout}");
    assert!(!compare(&dir, "old2.json", "new.json").contains("->"));
}
