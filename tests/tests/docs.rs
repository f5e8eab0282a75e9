//! The documents against the workspace as Cargo sees it (`cargo metadata --no-deps`), so they
//! cannot drift: every binary is named in ARCHITECTURE.md's and README's binary tables,
//! ARCHITECTURE.md's crate map ("Crates and their direction") holds exactly each crate's normal
//! dependencies on workspace crates, and README's layout names every top-level folder and every
//! crate's folder. A failure lists what is missing and what is extra, and for the crate map the
//! line each differing crate should have.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate sits in the workspace root")
        .to_path_buf()
}

fn read(name: &str) -> String {
    let path = root().join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The workspace's packages: name → (folder relative to the root, binaries, normal
/// dependencies on workspace packages).
#[derive(Debug)]
struct Package {
    folder: String,
    bins: BTreeSet<String>,
    deps: BTreeSet<String>,
}

/// The standard output of `command`, which must succeed.
fn stdout_of(command: &mut Command) -> Vec<u8> {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("running {command:?}: {e}"));
    assert!(
        out.status.success(),
        "{command:?}: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn workspace() -> BTreeMap<String, Package> {
    let metadata = stdout_of(
        Command::new(env!("CARGO"))
            .args([
                "metadata",
                "--format-version",
                "1",
                "--no-deps",
                "--manifest-path",
            ])
            .arg(root().join("Cargo.toml")),
    );
    let meta: Value = serde_json::from_slice(&metadata).expect("cargo metadata's JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let names: BTreeSet<&str> = packages
        .iter()
        .map(|p| p["name"].as_str().expect("a package name"))
        .collect();
    let root = root();
    packages
        .iter()
        .map(|p| {
            let manifest = Path::new(p["manifest_path"].as_str().expect("manifest_path"));
            let folder = manifest
                .parent()
                .and_then(|d| d.strip_prefix(&root).ok())
                .expect("a package inside the workspace root")
                .to_str()
                .expect("a UTF-8 folder")
                .to_owned();
            let bins = p["targets"]
                .as_array()
                .expect("targets")
                .iter()
                .filter(|t| {
                    t["kind"]
                        .as_array()
                        .is_some_and(|k| k.contains(&"bin".into()))
                })
                .map(|t| t["name"].as_str().expect("a target name").to_owned())
                .collect();
            // Normal dependencies only (kind null): dev- and build-dependencies are not edges
            // of the map.
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().expect("a dependency name"))
                .filter(|d| names.contains(d))
                .map(str::to_owned)
                .collect();
            let name = p["name"].as_str().expect("a package name").to_owned();
            (name, Package { folder, bins, deps })
        })
        .collect()
}

/// The lines of the section under the heading `heading`, up to the next heading of any level
/// (a line starting with `#` outside a code block).
fn section<'a>(doc: &'a str, file: &str, heading: &str) -> Vec<&'a str> {
    let mut lines = doc.lines().skip_while(|l| l.trim() != heading);
    assert!(lines.next().is_some(), "{file} has no heading {heading:?}");
    let mut in_code = false;
    lines
        .take_while(|l| {
            in_code ^= l.starts_with("```");
            in_code || !l.starts_with('#')
        })
        .collect()
}

/// The lines of the first fenced code block in `lines`.
fn code_block<'a>(lines: &[&'a str], file: &str, heading: &str) -> Vec<&'a str> {
    let mut it = lines.iter().skip_while(|l| !l.starts_with("```"));
    assert!(
        it.next().is_some(),
        "{file}: no code block under {heading:?}"
    );
    it.take_while(|l| !l.starts_with("```")).copied().collect()
}

/// The `backticked` names in the first column of the table whose header's first cell is
/// `first_header`, in `section`.
fn table_names(lines: &[&str], file: &str, first_header: &str) -> BTreeSet<String> {
    let mut rows = lines
        .iter()
        .skip_while(|l| l.split('|').nth(1).map(str::trim) != Some(first_header))
        .take_while(|l| l.starts_with('|'));
    assert!(
        rows.next().is_some(),
        "{file}: no table whose first column is {first_header:?}"
    );
    rows.skip(1) // the |---| line
        .filter_map(|row| row.split('|').nth(1))
        .flat_map(|cell| cell.split('`').skip(1).step_by(2))
        .map(str::to_owned)
        .collect()
}

fn names(set: &BTreeSet<String>) -> String {
    set.iter().cloned().collect::<Vec<_>>().join(", ")
}

/// Every binary in the binary table of `file` under `heading`, and nothing else there.
fn check_binary_table(file: &str, heading: &str, first_header: &str) {
    let bins: BTreeSet<String> = workspace().into_values().flat_map(|p| p.bins).collect();
    let doc = read(file);
    let listed = table_names(&section(&doc, file, heading), file, first_header);
    let missing: BTreeSet<_> = bins.difference(&listed).cloned().collect();
    let extra: BTreeSet<_> = listed.difference(&bins).cloned().collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "{file}'s table under {heading:?} differs from cargo metadata's [[bin]] targets:\n  \
         missing (built, not in the table): {}\n  extra (in the table, not built): {}",
        names(&missing),
        names(&extra)
    );
}

#[test]
fn architecture_names_every_binary() {
    check_binary_table("ARCHITECTURE.md", "## Processes", "process");
}

#[test]
fn readme_names_every_binary() {
    check_binary_table("README.md", "## Processes", "binary");
}

/// The crate names (`lfd-…` words outside parentheses) in `text`.
fn crate_names(text: &str) -> Vec<String> {
    let mut depth = 0usize;
    let outside: String = text
        .chars()
        .map(|c| {
            match c {
                '(' => depth += 1,
                ')' => depth = depth.saturating_sub(1),
                _ => {}
            }
            if depth == 0 && c != ')' { c } else { ' ' }
        })
        .collect();
    outside
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .filter(|w| w.starts_with("lfd-"))
        .map(str::to_owned)
        .collect()
}

/// The crate map of ARCHITECTURE.md: each crate named in it → the crates it points at.
///
/// The block's grammar: statements `A, B → C, D` (A and B each use C and D) separated by `;`
/// or by lines; a line starting with a space and without `→` continues the statement above; a
/// statement without `→` names crates that use no workspace crate; words that are not crate
/// names (group labels, "and the mcap crate") and anything in parentheses are comments.
fn crate_map(block: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let mut statements: Vec<String> = Vec::new();
    for line in block {
        let continues = line.starts_with(' ') && !line.contains('→');
        match statements.last_mut() {
            Some(last) if continues => {
                last.push(' ');
                last.push_str(line);
            }
            _ => statements.push((*line).to_owned()),
        }
    }
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for statement in statements.iter().flat_map(|s| s.split(';')) {
        match statement.split_once('→') {
            Some((users, used)) => {
                let used = crate_names(used);
                for user in crate_names(users) {
                    map.entry(user).or_default().extend(used.iter().cloned());
                }
            }
            None => {
                for leaf in crate_names(statement) {
                    map.entry(leaf).or_default();
                }
            }
        }
    }
    map
}

#[test]
fn architecture_crate_map_is_the_workspace_dependency_graph() {
    let heading = "## Crates and their direction";
    let doc = read("ARCHITECTURE.md");
    let documented = crate_map(&code_block(
        &section(&doc, "ARCHITECTURE.md", heading),
        "ARCHITECTURE.md",
        heading,
    ));
    let actual: BTreeMap<String, BTreeSet<String>> = workspace()
        .into_iter()
        .map(|(name, p)| (name, p.deps))
        .collect();
    let edges = |map: &BTreeMap<String, BTreeSet<String>>| -> BTreeSet<String> {
        map.iter()
            .flat_map(|(a, used)| used.iter().map(move |b| format!("{a} → {b}")))
            .collect()
    };
    let (want, have) = (edges(&actual), edges(&documented));
    let crates: BTreeSet<String> = actual.keys().cloned().collect();
    let mapped: BTreeSet<String> = documented.keys().cloned().collect();
    let differing: Vec<String> = actual
        .iter()
        .filter(|(name, deps)| documented.get(*name) != Some(deps))
        .map(|(name, deps)| {
            if deps.is_empty() {
                format!("  {name}: a leaf (no workspace dependency)")
            } else {
                format!("  {name} → {}", names(deps))
            }
        })
        .collect();
    assert!(
        differing.is_empty() && mapped.is_subset(&crates),
        "ARCHITECTURE.md's crate map differs from cargo metadata's normal dependencies:\n  \
         missing edges: {}\n  extra edges: {}\n  crates not in the map: {}\n  names in the map \
         that are no workspace crate: {}\nwhat cargo metadata says of each crate that differs:\n{}",
        names(&want.difference(&have).cloned().collect()),
        names(&have.difference(&want).cloned().collect()),
        names(&crates.difference(&mapped).cloned().collect()),
        names(&mapped.difference(&crates).cloned().collect()),
        differing.join("\n")
    );
}

/// The top-level folders of the files git tracks.
fn tracked_top_level_folders() -> BTreeSet<String> {
    let files = stdout_of(
        Command::new("git")
            .arg("-C")
            .arg(root())
            .args(["ls-files", "-z"]),
    );
    String::from_utf8(files)
        .expect("UTF-8 paths")
        .split('\0')
        .filter_map(|path| path.split_once('/').map(|(top, _)| top.to_owned()))
        .collect()
}

#[test]
fn readme_layout_names_every_top_level_folder_and_crate_folder() {
    let heading = "## Layout";
    let doc = read("README.md");
    let block = code_block(&section(&doc, "README.md", heading), "README.md", heading);
    let text = block.join("\n");
    // A top-level folder opens a line (`config/   …`); a crate's folder is named as a path
    // anywhere in the block (`config/ipc: lfd-ipc`), a top-level one by its line.
    let opened: BTreeSet<String> = block
        .iter()
        .filter(|l| !l.starts_with(' '))
        .filter_map(|l| l.split_whitespace().next())
        .filter_map(|w| w.strip_suffix('/'))
        .map(str::to_owned)
        .collect();
    let tops = tracked_top_level_folders();
    let missing_tops: BTreeSet<String> = tops.difference(&opened).cloned().collect();
    let stale_tops: BTreeSet<String> = opened.difference(&tops).cloned().collect();
    let named = |folder: &str| {
        text.match_indices(folder).any(|(i, _)| {
            let before = text[..i].chars().next_back();
            let after = text[i + folder.len()..].chars().next();
            !before.is_some_and(|c| c.is_alphanumeric() || c == '/' || c == '-' || c == '_')
                && !after.is_some_and(|c| c.is_alphanumeric() || c == '-' || c == '_')
        })
    };
    let missing_crates: BTreeSet<String> = workspace()
        .into_iter()
        .filter(|(_, p)| {
            if p.folder.contains('/') {
                !named(&p.folder)
            } else {
                !opened.contains(&p.folder)
            }
        })
        .map(|(name, p)| format!("{} ({name})", p.folder))
        .collect();
    assert!(
        missing_tops.is_empty() && stale_tops.is_empty() && missing_crates.is_empty(),
        "README.md's layout differs from the repository:\n  top-level folders it does not \
         name: {}\n  folders it names that git does not track: {}\n  crate folders it does not \
         name: {}",
        names(&missing_tops),
        names(&stale_tops),
        names(&missing_crates)
    );
}

#[test]
fn the_crate_map_grammar_reads_lists_continuations_comments_and_leaves() {
    let map = crate_map(&[
        "binaries   lfd-a (lfd-not-a-crate) → lfd-b, lfd-c,",
        "                              lfd-d (+ an SDK)",
        "algorithm  lfd-b → lfd-c;  lfd-c, lfd-d → lfd-e and the x crate",
        "leaves     lfd-e",
    ]);
    let set = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    assert_eq!(map["lfd-a"], set(&["lfd-b", "lfd-c", "lfd-d"]));
    assert_eq!(map["lfd-b"], set(&["lfd-c"]));
    assert_eq!(map["lfd-c"], set(&["lfd-e"]));
    assert_eq!(map["lfd-d"], set(&["lfd-e"]));
    assert_eq!(map["lfd-e"], set(&[]));
    assert_eq!(map.len(), 5, "{map:?}");
}
