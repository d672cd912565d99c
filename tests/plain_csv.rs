//! Every committed CSV under results/ reads with a strict reader: one header line, no comment
//! line, the same number of cells on every row (what pandas, polars and R read with their
//! default arguments).

use std::path::{Path, PathBuf};

fn csv_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.is_dir() {
            csv_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "csv") {
            out.push(path);
        }
    }
}

#[test]
fn every_committed_csv_has_one_header_and_rows_of_its_width() {
    let mut files = Vec::new();
    csv_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("results"), &mut files);
    // trace.csv files are not committed (git-ignored) but may be present locally: they are
    // plain too.
    assert!(files.len() > 1000, "{} CSV files under results/", files.len());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(!text.lines().any(|l| l.starts_with('#')), "{}: a comment line", f.display());
        let mut r = csv::ReaderBuilder::new().flexible(false).from_path(f).unwrap();
        let width = r.headers().unwrap_or_else(|e| panic!("{}: {e}", f.display())).len();
        assert!(width > 1, "{}: a header of {width} column", f.display());
        for (i, rec) in r.records().enumerate() {
            let rec = rec.unwrap_or_else(|e| panic!("{} row {}: {e}", f.display(), i + 2));
            assert_eq!(rec.len(), width, "{} row {}", f.display(), i + 2);
        }
    }
}
