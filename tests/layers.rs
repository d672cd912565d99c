//! The module map of src/lib.rs is a stack of layers: no module imports from one above it
//! (`crate::<module>` anywhere in its files, `use` or path).

mod common;

use std::path::Path;

/// Top to bottom, as in src/lib.rs; modules on one line share a layer.
const LAYERS: &[&[&str]] = &[
    &["cli"],
    &["experiment"],
    &["check"],
    &["report"],
    &["metrics"],
    &["sim"],
    &["safety"],
    &["human"],
    &["trajectory"],
    &["robot"],
    &["geometry"],
    &["folder", "io", "rng", "math", "error"],
];

fn layer_of(module: &str) -> usize {
    LAYERS.iter().position(|l| l.contains(&module)).unwrap_or_else(|| panic!("module {module} is in no layer"))
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let all = common::files_with_extension(&src, "rs");
    let mut upward = Vec::new();
    for f in &all {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().trim_end_matches(".rs").to_string();
        if first == "lib" || first == "main" {
            continue;
        }
        let own = layer_of(&first);
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            for (i, _) in line.match_indices("crate::") {
                let name: String =
                    line[i + 7..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                if LAYERS.iter().any(|l| l.contains(&name.as_str())) && layer_of(&name) < own {
                    upward.push(format!("{}:{}: {first} uses crate::{name}", rel.display(), n + 1));
                }
            }
        }
    }
    assert!(upward.is_empty(), "imports from a layer above:\n{}", upward.join("\n"));
}

/// docs/src/layout.md names every source file (by its name in its folder's row, or its path), every
/// folder at the top of the repository that git tracks, and nothing that does not exist.
#[test]
fn the_book_layout_matches_the_tree() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let section = std::fs::read_to_string(root.join("docs/src/layout.md")).unwrap();
    let rows: Vec<&str> = section.lines().filter(|l| l.starts_with("| `")).collect();
    let mut missing = Vec::new();
    let all = common::files_with_extension(&root.join("src"), "rs");
    for f in &all {
        let rel = f.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        if name == "mod.rs" || rel == "src/lib.rs" {
            continue;
        }
        let folder = rel.rsplit_once('/').map(|(d, _)| format!("`{d}/`")).unwrap_or_default();
        let named = rows.iter().any(|r| r.contains(&format!("`{rel}`")))
            || rows.iter().any(|r| r.starts_with(&format!("| {folder}")) && r.contains(&format!("`{name}`")))
            || rows.iter().any(|r| {
                // a nested folder's file, named in its parent folder's row (`strategies/`)
                let parent = rel.rsplitn(3, '/').nth(2).map(|d| format!("| `{d}/`"));
                parent.is_some_and(|p| r.starts_with(&p)) && r.contains(&format!("`{name}`"))
            });
        if !named {
            missing.push(rel);
        }
    }
    for dir in ["benches", "docs", "examples", "experiments", "humans", "results", "robots", "src", "tests"] {
        if !section.contains(&format!("`{dir}/")) {
            missing.push(format!("{dir}/"));
        }
    }
    assert!(missing.is_empty(), "docs/src/layout.md does not name: {missing:?}");
    // Every path a row starts with exists.
    for r in &rows {
        for path in r.trim_start_matches("| ").split(" |").next().unwrap().split(", ") {
            let path = path.trim().trim_matches('`');
            assert!(root.join(path).exists(), "docs/src/layout.md names {path}, which does not exist");
        }
    }
}
