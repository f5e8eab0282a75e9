//! What the integration tests on the shipped demonstration sets share.

use std::path::{Path, PathBuf};

/// The set folders under config/demos/`collection` (one demonstration set each), sorted.
pub fn set_dirs(collection: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config/demos")
        .join(collection);
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs
}
