//! The manual is checked as a user would use it: every command in a ```sh block of the
//! README and `docs/` runs as written, every ```toml block loads as a scene, every
//! tutorial scene renders the picture committed beside it, the scene-format page lists
//! every key the loader accepts, every relative link leads to a file, and the README
//! keeps to its length.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::TempDir;

/// The README and every page of the manual, with their text.
fn documents() -> Vec<(PathBuf, String)> {
    let mut paths = vec![PathBuf::from("README.md")];
    let mut pages: Vec<PathBuf> = std::fs::read_dir("docs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    paths.extend(pages);
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect()
}

/// The fenced blocks of `language` in `text`, each with the line it starts on.
fn blocks(text: &str, language: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        let fence = line.trim_start().strip_prefix("```");
        match (&mut current, fence) {
            (None, Some(info)) if info.trim() == language => current = Some((i + 1, String::new())),
            (Some(_), Some(_)) => found.push(current.take().unwrap()),
            (Some((_, body)), None) => {
                body.push_str(line);
                body.push('\n');
            }
            _ => {}
        }
    }
    found
}

/// Copies the folder `from` into `to`, recursively.
fn copy_folder(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_folder(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Longest a documented command may take in a debug build.
const COMMAND_LIMIT: std::time::Duration = std::time::Duration::from_secs(60);

#[test]
fn every_command_in_the_docs_runs_as_written() {
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_specula")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    for (doc, text) in documents() {
        for (line_number, block) in blocks(&text, "sh") {
            // Each block runs in a fresh folder holding a copy of examples/, its
            // commands in order (a later one may read an earlier one's output).
            let dir = TempDir::new("docs-commands");
            copy_folder(Path::new("examples"), &dir.path().join("examples"));
            for command in block
                .lines()
                .map(str::trim)
                .filter(|l| l.starts_with("specula "))
            {
                let start = std::time::Instant::now();
                let output = Command::new("bash")
                    .args(["-euo", "pipefail", "-c", command])
                    .current_dir(dir.path())
                    .env("PATH", &path)
                    .output()
                    .unwrap();
                let place = format!("{}:{line_number}: {command}", doc.display());
                assert!(
                    output.status.success(),
                    "{place}: exit {:?}: {}",
                    output.status.code(),
                    String::from_utf8_lossy(&output.stderr)
                );
                assert!(
                    start.elapsed() < COMMAND_LIMIT,
                    "{place}: took {:?}",
                    start.elapsed()
                );
                ran += 1;
            }
        }
    }
    // The README's and the tutorial's commands at least.
    assert!(ran >= 10, "only {ran} documented commands found");
}

#[test]
fn every_toml_block_in_the_docs_is_a_scene_that_loads() {
    let dir = TempDir::new("docs-toml");
    copy_folder(Path::new("examples"), &dir.path().join("examples"));
    let mut loaded = 0;
    for (doc, text) in documents() {
        for (line_number, block) in blocks(&text, "toml") {
            // Files a block names resolve as from a scene in examples/scenes.
            let path = dir.path().join("examples/scenes/block.toml");
            std::fs::write(&path, &block).unwrap();
            if let Err(e) = specula::Scene::load(&path) {
                panic!("{}:{line_number}: {e}\n{block}", doc.display());
            }
            loaded += 1;
        }
    }
    assert!(loaded >= 10, "only {loaded} TOML blocks found");
}

#[test]
fn every_tutorial_scene_renders_its_committed_picture() {
    let dir = TempDir::new("docs-pictures");
    let tutorial = std::fs::read_to_string("docs/tutorial.md").unwrap();
    let mut scenes: Vec<PathBuf> = std::fs::read_dir("examples/scenes")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 10, "{scenes:?}");
    for scene in &scenes {
        let stem = scene.file_stem().unwrap().to_str().unwrap();
        assert!(
            tutorial.contains(&format!("examples/scenes/{stem}.toml")),
            "docs/tutorial.md never names {}",
            scene.display()
        );
        let committed = format!("docs/images/{stem}.png");
        let rendered = dir.path().join(format!("{stem}.png"));
        let render = crate::common::specula_command()
            .args(["render", scene.to_str().unwrap(), "--backend", "cpu", "-o"])
            .arg(&rendered)
            .output()
            .unwrap();
        assert!(
            render.status.success(),
            "{}: {}",
            scene.display(),
            String::from_utf8_lossy(&render.stderr)
        );
        // The same command made the committed picture: at most one level apart
        // anywhere (the images are the same on every machine and thread count).
        let diff = crate::common::specula_command()
            .args(["diff", &committed, rendered.to_str().unwrap()])
            .args(["--threshold", "1", "--allow", "0"])
            .output()
            .unwrap();
        assert!(
            diff.status.success(),
            "{committed} is not what {} renders (examples/render-images.sh makes it again): {}{}",
            scene.display(),
            String::from_utf8_lossy(&diff.stdout),
            String::from_utf8_lossy(&diff.stderr)
        );
    }
}

/// The keys the loader accepts in a table, from its error for a key it does not know.
fn accepted_keys(probe: &str) -> Vec<String> {
    let error = specula::scene::toml::parse(probe, Path::new("probe.toml"), Path::new("."))
        .expect_err("an unknown key is an error")
        .to_string();
    let expected = error
        .split_once("expected")
        .unwrap_or_else(|| panic!("{probe:?}: the error lists no keys: {error}"))
        .1;
    expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The keys in the first column of the tables under `heading` in `page`.
fn documented_keys(page: &str, heading: &str) -> Vec<String> {
    let start = page
        .find(&format!("\n## {heading}\n"))
        .unwrap_or_else(|| panic!("docs/scene-format.md has no section ## {heading}"));
    let section = &page[start + 1..];
    let end = section[3..].find("\n## ").map_or(section.len(), |i| i + 3);
    section[..end]
        .lines()
        .filter_map(|line| line.strip_prefix("| `"))
        .filter_map(|rest| rest.split_once('`'))
        .map(|(key, _)| key.to_string())
        .collect()
}

#[test]
fn the_scene_format_page_lists_every_key_the_loader_accepts() {
    let page = std::fs::read_to_string("docs/scene-format.md").unwrap();
    for (heading, probe) in [
        ("The tables", "zz_unknown = 1"),
        ("`[camera]`", "[camera]\nzz_unknown = 1"),
        ("`[render]`", "[render]\nzz_unknown = 1"),
        ("`[[material]]`", "[[material]]\nzz_unknown = 1"),
        ("`[[light]]`", "[[light]]\nzz_unknown = 1"),
        ("`[[area_light]]`", "[[area_light]]\nzz_unknown = 1"),
        ("`[[sphere]]`", "[[sphere]]\nzz_unknown = 1"),
        ("`[[plane]]`", "[[plane]]\nzz_unknown = 1"),
        ("`[[polygon]]`", "[[polygon]]\nzz_unknown = 1"),
        ("`[[mesh]]`", "[[mesh]]\nzz_unknown = 1"),
        (
            "`[[mesh]].uv_sphere`",
            "[[mesh]]\nuv_sphere = { zz_unknown = 1 }",
        ),
    ] {
        let accepted = accepted_keys(probe);
        assert!(accepted.len() >= 2, "{heading}: {accepted:?}");
        let documented = documented_keys(&page, heading);
        for key in &accepted {
            assert!(
                documented.contains(key),
                "docs/scene-format.md, {heading}: the loader accepts `{key}` but the page does not list it"
            );
        }
        for key in &documented {
            assert!(
                accepted.contains(key),
                "docs/scene-format.md, {heading}: lists `{key}`, which the loader refuses"
            );
        }
    }
}

#[test]
fn every_relative_link_leads_to_a_file_and_the_readme_keeps_to_its_length() {
    for (doc, text) in documents() {
        let folder = doc.parent().unwrap();
        for target in text
            .split("](")
            .skip(1)
            .filter_map(|rest| rest.split_once(')'))
        {
            let link = target.0.split('#').next().unwrap();
            if link.is_empty() || link.contains("://") || link.starts_with("mailto:") {
                continue;
            }
            assert!(
                folder.join(link).exists(),
                "{}: the link {link} leads nowhere",
                doc.display()
            );
        }
    }
    let readme = std::fs::read_to_string("README.md").unwrap();
    let lines = readme.lines().count();
    assert!(
        lines <= 250,
        "README.md has {lines} lines; the manual lives in docs/"
    );
}

#[test]
fn the_cli_page_describes_every_option_of_every_subcommand() {
    let page = std::fs::read_to_string("docs/cli.md").unwrap();
    let help = |args: &[&str]| {
        let output = crate::common::specula_command()
            .args(args)
            .output()
            .unwrap();
        String::from_utf8_lossy(&output.stdout).into_owned()
    };
    let top = help(&["--help"]);
    let commands: Vec<&str> = top
        .split_once("Commands:")
        .unwrap()
        .1
        .split_once("Options:")
        .unwrap()
        .0
        .lines()
        .filter_map(|line| line.split_whitespace().next())
        .filter(|&name| name != "help")
        .collect();
    assert!(commands.len() >= 8, "{commands:?}");
    for command in commands {
        let heading = format!("`specula {command}`");
        let start = page
            .lines()
            .position(|l| l.starts_with("## ") && l.contains(&heading))
            .unwrap_or_else(|| panic!("docs/cli.md has no section for {heading}"));
        let section: Vec<&str> = page
            .lines()
            .skip(start + 1)
            .take_while(|l| !l.starts_with("## "))
            .collect();
        let section = section.join("\n");
        let options = help(&[command, "--help"]);
        let flags = options
            .split_once("Options:")
            .map_or("", |(_, rest)| rest)
            .lines()
            .flat_map(|line| line.split_whitespace())
            .filter(|word| word.starts_with("--") && *word != "--help")
            .map(|word| word.trim_end_matches(','));
        for flag in flags {
            assert!(
                section.contains(&format!("`{flag}")) || section.contains(&format!(" {flag}")),
                "docs/cli.md, {heading}: {flag} is not described"
            );
        }
    }
}
