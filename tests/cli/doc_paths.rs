//! Every path docs/ARCHITECTURE.md names in backticks exists: a name with a `/` or a file
//! extension must be the end of some file's or folder's path in the checkout (a folder
//! named with a trailing `/`). Placeholders in capitals (`passes/NAME.rs`) are left aside.

use std::path::{Path, PathBuf};

const EXTENSIONS: [&str; 8] = [".rs", ".wgsl", ".toml", ".md", ".json", ".py", ".sh", ".png"];

/// Every file and folder of the checkout, as `/`-joined paths from its root.
fn checkout_paths(root: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut todo: Vec<PathBuf> = vec![root.to_path_buf()];
    while let Some(dir) = todo.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if name == "target" || name.starts_with('.') {
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
            if p.is_dir() {
                out.push(format!("{rel}/"));
                todo.push(p);
            } else {
                out.push(rel);
            }
        }
    }
    out
}

/// The names in backticks of `text` that read as paths.
fn named_paths(text: &str) -> Vec<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .filter(|t| !t.contains(' ') && !t.is_empty())
        .filter(|t| t.contains('/') || EXTENSIONS.iter().any(|e| t.ends_with(e)))
        .filter(|t| !t.split(['/', '.']).any(|part| part.len() > 1 && part.chars().all(|c| c.is_ascii_uppercase())))
        .map(String::from)
        .collect()
}

/// Whether `name` ends some path of `paths` at a component boundary.
fn exists(paths: &[String], name: &str) -> bool {
    let name = name.trim_start_matches("./");
    paths.iter().any(|p| p == name || p.ends_with(&format!("/{name}")))
}

#[test]
fn every_path_the_architecture_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/ARCHITECTURE.md")).unwrap();
    let paths = checkout_paths(root);
    let named = named_paths(&text);
    assert!(named.len() > 50, "only {} paths named", named.len());
    let missing: Vec<&String> = named.iter().filter(|n| !exists(&paths, n)).collect();
    assert!(missing.is_empty(), "docs/ARCHITECTURE.md names paths that do not exist: {missing:?}");
}

#[test]
fn a_missing_path_is_found_and_placeholders_are_not_paths() {
    let paths = vec!["src/".to_string(), "src/cli.rs".to_string(), "crates/a/src/passes/".to_string()];
    assert_eq!(named_paths("`cli.rs` and `passes/NAME.rs`, `sylva fly`, `Frames`"), ["cli.rs"]);
    assert!(exists(&paths, "cli.rs") && exists(&paths, "src/cli.rs") && exists(&paths, "passes/"));
    assert!(!exists(&paths, "li.rs") && !exists(&paths, "gone.rs") && !exists(&paths, "passes"));
}
