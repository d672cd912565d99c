//! The book in `docs/` and the README's front door: every link between them resolves (files and
//! heading anchors), SUMMARY.md lists every chapter, the README stays a front door, its Table 2
//! is the committed one, and every shell command quoted in a fenced block is either run here
//! (`sh,run`), run by `.ci/run` (`sh,ci`), or marked as not run (`sh,not-run`).

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::ROOT;

/// A fenced code block: its info string (`sh,run`), its lines and where it starts.
struct Block {
    file: String,
    line: usize,
    info: String,
    text: Vec<String>,
}

/// Every Markdown file the book and the front door consist of: README.md, docs/src/*.md.
fn pages() -> Vec<PathBuf> {
    let mut out = vec![Path::new(ROOT).join("README.md")];
    out.extend(common::files_with_extension(&Path::new(ROOT).join("docs/src"), "md"));
    out
}

fn rel(path: &Path) -> String {
    path.strip_prefix(ROOT).unwrap_or(path).to_string_lossy().replace('\\', "/")
}

/// The prose lines of a page (fenced blocks blanked, so line numbers stay) and its fenced blocks.
fn split(path: &Path) -> (Vec<String>, Vec<Block>) {
    let text = common::read(path);
    let (mut prose, mut blocks) = (Vec::new(), Vec::new());
    let mut open: Option<Block> = None;
    for (i, line) in text.lines().enumerate() {
        let fence = line.trim_start().starts_with("```");
        match (&mut open, fence) {
            (None, true) => {
                let info = line.trim_start().trim_start_matches('`').trim().to_string();
                open = Some(Block { file: rel(path), line: i + 1, info, text: Vec::new() });
                prose.push(String::new());
            }
            (Some(_), true) => {
                blocks.push(open.take().unwrap());
                prose.push(String::new());
            }
            (Some(b), false) => {
                b.text.push(line.to_string());
                prose.push(String::new());
            }
            (None, false) => prose.push(line.to_string()),
        }
    }
    assert!(open.is_none(), "{}: a fenced block is never closed", rel(path));
    (prose, blocks)
}

/// A line with its inline code spans removed (a `[x](y)` inside backticks is not a link).
fn without_code_spans(line: &str) -> String {
    let mut out = String::new();
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
        } else if !in_code {
            out.push(c);
        }
    }
    out
}

/// The targets of every Markdown link and image on a line: `[text](target)`, `![alt](target)`.
fn link_targets(line: &str) -> Vec<String> {
    let line = without_code_spans(line);
    let mut out = Vec::new();
    let mut rest = line.as_str();
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        let end = after.find(')').unwrap_or(after.len());
        out.push(after[..end].trim().to_string());
        rest = &after[end.min(after.len())..];
    }
    out
}

/// mdBook's id of a heading: its text without Markdown's code marks, lower case, letters, digits,
/// `-` and `_` kept, white space turned into `-`, anything else dropped (mdbook's `normalize_id`).
fn heading_id(text: &str) -> String {
    let mut id = String::new();
    for c in text.trim().chars() {
        if c.is_alphanumeric() || c == '-' || c == '_' {
            id.extend(c.to_lowercase());
        } else if c.is_whitespace() {
            id.push('-');
        }
    }
    id
}

/// The anchors a page's headings give, with mdBook's `-1`, `-2` for repeated ones.
fn anchors(path: &Path) -> BTreeSet<String> {
    let (prose, _) = split(path);
    let mut seen = BTreeSet::new();
    for line in prose.iter().filter(|l| l.starts_with('#')) {
        let base = heading_id(line.trim_start_matches('#'));
        let mut id = base.clone();
        let mut k = 1;
        while seen.contains(&id) {
            id = format!("{base}-{k}");
            k += 1;
        }
        seen.insert(id);
    }
    seen
}

#[test]
fn heading_ids_are_mdbooks() {
    // The ids mdBook 0.5.4 gave these headings of this book (read off its HTML output).
    assert_eq!(heading_id(" Results: Table 2"), "results-table-2");
    assert_eq!(
        heading_id(" Beyond the paper: `free-final` and `iso-dynamic`"),
        "beyond-the-paper-free-final-and-iso-dynamic"
    );
    assert_eq!(heading_id(" What was identified, from what"), "what-was-identified-from-what");
}

/// Every relative link of every page names a file that exists, and an anchor its headings give.
#[test]
fn every_internal_link_resolves() {
    let mut broken = Vec::new();
    for page in pages() {
        let (prose, _) = split(&page);
        for (i, line) in prose.iter().enumerate() {
            for target in link_targets(line) {
                if target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
                let dest = if file.is_empty() { page.clone() } else { page.parent().unwrap().join(file) };
                let at = format!("{}:{}: ({target})", rel(&page), i + 1);
                if !dest.exists() {
                    broken.push(format!("{at}: no such file"));
                } else if !anchor.is_empty() {
                    if dest.extension().is_none_or(|e| e != "md") {
                        broken.push(format!("{at}: an anchor into a file that is not a page"));
                    } else if !anchors(&dest).contains(anchor) {
                        broken.push(format!("{at}: {} has no heading #{anchor}", rel(&dest)));
                    }
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// The link checker above catches what it should: a missing file, a missing anchor.
#[test]
fn the_link_check_finds_broken_links() {
    assert_eq!(link_targets("see [a](b.md#c) and `[not](a link)` and ![i](x.png)"), ["b.md#c", "x.png"]);
    let ids = anchors(&Path::new(ROOT).join("docs/src/reproduce.md"));
    assert!(ids.contains("results-table-2") && !ids.contains("results-table-3"));
}

/// SUMMARY.md lists every chapter in docs/src once, and nothing else.
#[test]
fn the_summary_lists_every_chapter() {
    let src = Path::new(ROOT).join("docs/src");
    let (prose, _) = split(&src.join("SUMMARY.md"));
    let listed: Vec<String> = prose.iter().flat_map(|l| link_targets(l)).collect();
    let unique: BTreeSet<&String> = listed.iter().collect();
    assert_eq!(unique.len(), listed.len(), "SUMMARY.md lists a chapter twice: {listed:?}");
    let files: BTreeSet<String> = common::files_with_extension(&src, "md")
        .iter()
        .map(|p| p.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/"))
        .filter(|p| p != "SUMMARY.md")
        .collect();
    let listed: BTreeSet<String> = listed.into_iter().collect();
    assert_eq!(listed, files, "SUMMARY.md and the chapters in docs/src differ");
}

/// The README is a front door: at most 300 lines, the two commands, links into the book.
#[test]
fn the_readme_is_a_front_door() {
    let readme = common::read_rel("README.md");
    let lines = readme.lines().count();
    assert!(lines <= 300, "README.md has {lines} lines (at most 300: the rest belongs in docs/)");
    let (_, blocks) = split(&Path::new(ROOT).join("README.md"));
    let commands: Vec<&str> = blocks.iter().flat_map(|b| b.text.iter().map(String::as_str)).collect();
    for c in ["cargo run --release -- run experiments/table2.toml", "cargo test --release"] {
        assert!(commands.contains(&c), "README.md does not quote `{c}`");
    }
}

/// The README's Table 2 rows are the committed results/table2/table2.md's, to the character.
#[test]
fn the_readmes_table_2_is_the_committed_one() {
    let readme = common::read_rel("README.md");
    let committed = common::read_rel("results/table2/table2.md");
    let rows: Vec<&str> = readme.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| you want")).collect();
    let table: Vec<&&str> = rows.iter().filter(|r| r.contains(" ± ") || r.starts_with("| *paper*")).collect();
    assert_eq!(table.len(), 6, "README.md's Table 2 should have three approaches and three paper rows");
    for r in table {
        assert!(committed.lines().any(|l| l == *r), "README.md's row is not results/table2/table2.md's:\n{r}");
    }
}

/// The shell commands of a block: `\`-continued lines joined, comments and blank lines dropped,
/// `cargo run --release --` spelled as the binary it runs.
fn commands(lines: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    let mut pending = String::new();
    for line in lines {
        let line = match line.find(" #") {
            // a ` #` outside quotes starts a comment
            Some(i) if line[..i].matches('"').count() % 2 == 0 => &line[..i],
            _ => line.as_str(),
        };
        let line = line.trim();
        if line.starts_with('#') {
            continue;
        }
        if let Some(head) = line.strip_suffix('\\') {
            pending.push_str(head.trim());
            pending.push(' ');
            continue;
        }
        pending.push_str(line);
        let c = pending.split_whitespace().collect::<Vec<_>>().join(" ");
        pending.clear();
        if !c.is_empty() {
            out.push(normalize(&c));
        }
    }
    out
}

fn normalize(command: &str) -> String {
    match command.strip_prefix("cargo run --release -- ") {
        Some(rest) => format!("./target/release/safezones {rest}"),
        None => command.to_string(),
    }
}

fn shell_blocks() -> Vec<Block> {
    let mut out = Vec::new();
    for page in pages() {
        let (_, blocks) = split(&page);
        out.extend(blocks.into_iter().filter(|b| {
            let lang = b.info.split(',').next().unwrap_or("");
            matches!(lang, "sh" | "bash" | "shell" | "console")
        }));
    }
    out
}

fn mark(b: &Block) -> &str {
    b.info.split_once(',').map_or("", |(_, m)| m.trim())
}

/// Every quoted shell block says who runs it; the `ci` ones are in `.ci/run`, each command the
/// start of one of its lines, followed by nothing, a pipe, a redirection or an `--out` folder.
#[test]
fn every_quoted_command_is_run_or_marked() {
    let ci_lines: Vec<String> = commands(&common::read_rel(".ci/run").lines().map(String::from).collect::<Vec<_>>());
    let mut problems = Vec::new();
    for b in shell_blocks() {
        let at = format!("{}:{}", b.file, b.line);
        match mark(&b) {
            "run" | "not-run" => {}
            "ci" => {
                for c in commands(&b.text) {
                    // CI may send the output on or name the folder it writes; nothing else.
                    let found = ci_lines.iter().any(|l| {
                        l.strip_prefix(c.as_str()).is_some_and(|rest| {
                            rest.is_empty() || [" |", " 2>&1", " --out "].iter().any(|s| rest.starts_with(s))
                        })
                    });
                    if !found {
                        problems.push(format!("{at}: `{c}` is marked ci but .ci/run does not run it"));
                    }
                }
            }
            other => problems.push(format!("{at}: `{}` has mark {other:?}; allowed: run, ci, not-run", b.info)),
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Copy a folder tree (the test's own copy of robots/, humans/, ..., so that a command that
/// writes, such as `robot new --force`, cannot touch the checkout).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), &dest).unwrap();
        }
    }
}

/// The `sh,run` blocks, run in a copy of the files they read: each command exits 0.
#[test]
fn the_books_run_commands_succeed() {
    let dir = common::temp_dir("book-commands");
    for d in ["robots", "humans", "experiments", "data"] {
        copy_tree(&Path::new(ROOT).join(d), &dir.join(d));
    }
    let bin = env!("CARGO_BIN_EXE_safezones");
    let mut ran = 0;
    for b in shell_blocks().iter().filter(|b| mark(b) == "run") {
        for c in commands(&b.text) {
            // The committed results folders a command reads, copied in.
            for word in c.split_whitespace().filter(|w| w.starts_with("results/")) {
                let folder: String = word.split('/').take(2).collect::<Vec<_>>().join("/");
                let src = Path::new(ROOT).join(&folder);
                if src.is_dir() && !dir.join(&folder).exists() {
                    copy_tree(&src, &dir.join(&folder));
                }
            }
            let line = c.replacen("./target/release/safezones", bin, 1);
            assert!(line.starts_with(bin), "{}:{}: `{c}` is not a safezones command", b.file, b.line);
            let o = Command::new("sh").arg("-c").arg(&line).current_dir(&dir).output().unwrap();
            assert!(
                o.status.success(),
                "{}:{}: `{c}` failed ({}):\n{}",
                b.file,
                b.line,
                o.status,
                String::from_utf8_lossy(&o.stderr)
            );
            ran += 1;
        }
    }
    assert!(ran >= 10, "only {ran} commands marked run");
    let _ = std::fs::remove_dir_all(&dir);
}

/// One table of docs/src/reference.md: the file kind, the TOML paths its heading names
/// (`[capsule.a]`, `[[task.pinned]]`; "" for the top level), an optional `where k = "v"`, and
/// the keys of its rows.
struct RefTable {
    kind: String,
    heading: String,
    paths: Vec<(String, bool)>,
    assign: Option<(String, String)>,
    keys: BTreeSet<String>,
}

fn code_spans(s: &str) -> Vec<String> {
    s.split('`').skip(1).step_by(2).map(String::from).collect()
}

fn reference_tables() -> (Vec<RefTable>, Vec<String>) {
    let text = common::read_rel("docs/src/reference.md");
    let (mut tables, mut no_params) = (Vec::<RefTable>::new(), Vec::new());
    let mut kind = String::new();
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            kind = h.split(" (").next().unwrap().to_string();
        } else if let Some(h) = line.strip_prefix("### ") {
            let (names, assign) = match h.split_once(" where ") {
                Some((n, a)) => {
                    let a = code_spans(a).remove(0);
                    let (k, v) = a.split_once(" = ").expect("where `k = \"v\"`");
                    (n, Some((k.to_string(), v.trim_matches('"').to_string())))
                }
                None => (h, None),
            };
            let paths = if names == "Top level" {
                vec![(String::new(), false)]
            } else {
                code_spans(names)
                    .iter()
                    .map(|s| {
                        let array = s.starts_with("[[");
                        (s.trim_matches(|c| c == '[' || c == ']').to_string(), array)
                    })
                    .collect()
            };
            assert!(!paths.is_empty(), "reference.md: heading {h:?} names no table");
            tables.push(RefTable { kind: kind.clone(), heading: h.to_string(), paths, assign, keys: BTreeSet::new() });
        } else if line.starts_with("| `") {
            let key = code_spans(line).remove(0);
            tables.last_mut().expect("a row before any table").keys.insert(key);
        } else if line.starts_with("Strategies without parameters") {
            no_params = code_spans(line.split(':').nth(1).unwrap().split('.').next().unwrap());
        }
    }
    (tables, no_params)
}

/// The table at `path` in `doc`, made if missing: a dotted path, each step into a table or into
/// the first table of an array of tables; `array` makes a missing last step an array of tables.
fn table_at<'a>(doc: &'a mut toml::Table, path: &str, array: bool) -> &'a mut toml::Table {
    let mut t = doc;
    let steps: Vec<&str> = if path.is_empty() { Vec::new() } else { path.split('.').collect() };
    for (i, step) in steps.iter().enumerate() {
        let last = i + 1 == steps.len();
        let entry = t.entry(step.to_string()).or_insert_with(|| {
            if last && array {
                toml::Value::Array(vec![toml::Value::Table(toml::Table::new())])
            } else {
                toml::Value::Table(toml::Table::new())
            }
        });
        t = match entry {
            toml::Value::Table(x) => x,
            toml::Value::Array(a) => a[0].as_table_mut().unwrap_or_else(|| panic!("{path}: {step} is not tables")),
            other => panic!("{path}: {step} is {other}, not a table"),
        };
    }
    t
}

/// The keys a loader's "unknown field" message says it allows.
fn allowed_in(message: &str) -> Option<BTreeSet<String>> {
    if message.contains("there are no fields") {
        return Some(BTreeSet::new());
    }
    let tail = &message[message.find("unknown field `")?..];
    let tail = &tail[tail.find(", expected ")? + ", expected ".len()..];
    let tail = tail.lines().next().unwrap();
    Some(code_spans(tail).into_iter().collect())
}

/// What the loader of `kind` says about the base file of that kind with `zzz_probe = 1` in the
/// table at `path`.
fn probe(kind: &str, path: &str, array: bool, assign: Option<&(String, String)>, dir: &Path) -> String {
    let root = Path::new(ROOT);
    let base = match kind {
        "Experiment files" => "experiments/table2.toml",
        "Robot files" => "robots/panda.toml",
        "Human files" => "humans/operator-p95.toml",
        "Baseline files" => "results/baseline/ci.toml",
        "Body-region files" => "data/pfl-regions.toml",
        other => panic!("reference.md: no loader for the file kind {other:?}"),
    };
    let text = common::with_absolute_model_paths(&common::read_rel(base));
    let mut doc: toml::Table = text.parse().unwrap();
    match assign {
        // a strategy's parameters: the approach names the strategy, its params get the probe
        Some((k, v)) if path.ends_with(".params") => {
            let parent = table_at(&mut doc, path.trim_end_matches(".params"), false);
            parent.insert(k.clone(), toml::Value::String(v.clone()));
            parent.insert("params".into(), toml::Value::Table(toml::Table::new()));
        }
        // a tagged table (`[motion] type = ...`): only the tag and the probe
        Some((k, v)) => {
            let t = table_at(&mut doc, path, array);
            t.clear();
            t.insert(k.clone(), toml::Value::String(v.clone()));
        }
        None => {}
    }
    table_at(&mut doc, path, array).insert("zzz_probe".into(), toml::Value::Integer(1));
    let text = toml::to_string(&doc).unwrap();
    let file = dir.join(format!("probe-{}.toml", kind.split(' ').next().unwrap().to_lowercase()));
    std::fs::write(&file, &text).unwrap();
    let result = match kind {
        "Experiment files" => safezones::experiment::Experiment::load(&file).map(|_| ()),
        "Robot files" => safezones::robot::RobotModel::from_toml_str(&root.join(base), &text).map(|_| ()),
        "Human files" => safezones::human::HumanModel::from_toml_str(&root.join(base), &text).map(|_| ()),
        "Baseline files" => safezones::check::read_baseline(&file).map(|_| ()),
        _ => safezones::safety::pfl::PflLimits::from_toml_str(&root.join(base), &text).map(|_| ()),
    };
    match result {
        Ok(()) => "accepted".into(),
        Err(e) => format!("{e:#}"),
    }
}

/// docs/src/reference.md lists, for every table of every input file, exactly the keys the
/// loaders accept there; and every registered strategy, with its parameters or as one without.
#[test]
fn the_reference_lists_every_key_the_loaders_accept() {
    let dir = common::temp_dir("book-reference");
    let (tables, no_params) = reference_tables();
    assert!(tables.len() >= 50, "reference.md has only {} tables", tables.len());
    let mut wrong = Vec::new();
    for t in &tables {
        for (path, array) in &t.paths {
            let message = probe(&t.kind, path, *array, t.assign.as_ref(), &dir);
            match allowed_in(&message) {
                Some(allowed) if allowed == t.keys => {}
                Some(allowed) => wrong.push(format!(
                    "{} / {}: the loader allows {:?} (missing here: {:?}; not read: {:?})",
                    t.kind,
                    t.heading,
                    allowed,
                    allowed.difference(&t.keys).collect::<Vec<_>>(),
                    t.keys.difference(&allowed).collect::<Vec<_>>()
                )),
                None => wrong.push(format!("{} / {} ({path}): no list of keys in: {message}", t.kind, t.heading)),
            }
        }
    }
    // Every registered strategy has its section or is one without parameters (probed as such).
    let registry = safezones::safety::Registry::builtin();
    for name in registry.names().split(", ") {
        let with = tables.iter().any(|t| t.assign.as_ref().is_some_and(|(k, v)| k == "strategy" && v == name));
        if with == no_params.iter().any(|n| n == name) {
            wrong.push(format!(
                "strategy {name}: listed {} times (a section, or among those without parameters)",
                if with { 2 } else { 0 }
            ));
        }
        if !with {
            let assign = ("strategy".to_string(), name.to_string());
            let message = probe("Experiment files", "approach.params", false, Some(&assign), &dir);
            if allowed_in(&message) != Some(BTreeSet::new()) {
                wrong.push(format!("strategy {name} is listed without parameters, but: {message}"));
            }
        }
    }
    assert!(wrong.is_empty(), "docs/src/reference.md disagrees with the loaders:\n{}", wrong.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The probe catches what it should: an invented row, a missing one.
#[test]
fn the_reference_check_sees_a_wrong_row() {
    let dir = common::temp_dir("book-reference-probe");
    let message = probe("Experiment files", "supervisor", false, None, &dir);
    let allowed = allowed_in(&message).expect(&message);
    assert!(allowed.contains("reaction_time_s") && !allowed.contains("zzz_probe"), "{allowed:?}");
    let assign = ("type".to_string(), "stationary".to_string());
    let stationary = allowed_in(&probe("Human files", "motion", false, Some(&assign), &dir)).unwrap();
    assert!(!stationary.contains("corners_m"), "{stationary:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
