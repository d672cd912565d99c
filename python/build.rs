//! Bundles the shipped robots, humans and experiments (their text files; the collision meshes,
//! which only `robot fit-capsules` reads, stay out) into the extension, so that an installed
//! wheel runs `safezones.load("table2")` with no checkout.

use std::path::{Path, PathBuf};

const FOLDERS: [&str; 3] = ["robots", "humans", "experiments"];
const MESHES: [&str; 4] = ["stl", "dae", "obj", "ply"];

fn files(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).expect("a shipped folder").flatten().map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            files(root, &path, out);
        } else {
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
            if !MESHES.contains(&ext.as_str()) {
                out.push(path.strip_prefix(root).expect("under the root").to_path_buf());
            }
        }
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("python/ is in the repository").to_path_buf();
    let mut list = Vec::new();
    for folder in FOLDERS {
        println!("cargo:rerun-if-changed={}", root.join(folder).display());
        files(&root, &root.join(folder), &mut list);
    }
    let mut code = String::from("/// The bundled files: (path from the repository's root, contents).\npub static FILES: &[(&str, &[u8])] = &[\n");
    for rel in &list {
        let name = rel.to_str().expect("a UTF-8 path").replace('\\', "/");
        code += &format!("    ({name:?}, include_bytes!({:?})),\n", root.join(rel).display().to_string());
    }
    code += "];\n";
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("bundled.rs");
    std::fs::write(out, code).expect("OUT_DIR is writable");
}
