//! The ground floor holds: read from `cargo metadata`, no crate under `config/` depends
//! (normal, dev or build) on one under `daemon/`, `plant/`, `client/` or `tools/`, and none
//! under `plant/` on one under `daemon/`. A failure names every offending edge.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A crate under the first folder depends on none under the others.
const FORBIDDEN: &[(&str, &[&str])] = &[
    ("config", &["daemon", "plant", "client", "tools"]),
    ("plant", &["daemon"]),
];

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("config/ sits in the workspace root")
        .to_owned()
}

/// The top-level folder of `path` inside the workspace (`config`, `daemon`, …).
fn floor(root: &Path, path: &Path) -> Option<String> {
    let rel = path.strip_prefix(root).ok()?;
    Some(
        rel.components()
            .next()?
            .as_os_str()
            .to_string_lossy()
            .into_owned(),
    )
}

/// Every (package, its folder, dependency, its folder, kind) edge between workspace crates.
fn edges(root: &Path) -> Vec<(String, String, String, String, String)> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .arg("--manifest-path")
        .arg(root.join("Cargo.toml"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    let mut edges = Vec::new();
    for p in meta["packages"].as_array().expect("packages") {
        let manifest = Path::new(p["manifest_path"].as_str().expect("manifest_path"));
        let Some(from) = floor(root, manifest) else {
            continue;
        };
        for d in p["dependencies"].as_array().expect("dependencies") {
            let Some(path) = d["path"].as_str() else {
                continue;
            };
            let Some(to) = floor(root, Path::new(path)) else {
                continue;
            };
            let kind = d["kind"].as_str().unwrap_or("normal").to_owned();
            let name = |v: &serde_json::Value| v.as_str().unwrap_or("?").to_owned();
            edges.push((name(&p["name"]), from.clone(), name(&d["name"]), to, kind));
        }
    }
    edges
}

#[test]
fn no_ground_crate_depends_on_a_crate_above_it() {
    let root = workspace_root();
    let edges = edges(&root);
    assert!(
        edges
            .iter()
            .any(|(p, _, d, _, _)| p == "lfd-plant" && d == "lfd-config"),
        "the metadata lists the workspace's path dependencies: {edges:?}"
    );
    let offending: Vec<String> = edges
        .iter()
        .filter(|(_, from, _, to, _)| {
            FORBIDDEN
                .iter()
                .any(|(f, above)| f == from && above.contains(&to.as_str()))
        })
        .map(|(p, from, d, to, kind)| format!("{p} ({from}/) → {d} ({to}/), {kind}"))
        .collect();
    assert!(
        offending.is_empty(),
        "dependencies that turn the ground floor over:\n  {}",
        offending.join("\n  ")
    );
}
