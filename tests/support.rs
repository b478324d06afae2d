//! Helpers shared by the end-to-end tests: where the repository's files are.
use std::path::PathBuf;

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A path below the repository root.
pub fn repo_path(relative: &str) -> PathBuf {
    repo_root().join(relative)
}
