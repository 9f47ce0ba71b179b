//! Stamps the git commit the extension is built from into it (`_core.build_info()`), so
//! that a study run from a non-editable install (`pip install .`, a wheel) still records
//! which source it ran (issue 21, item 7). An editable install asks git at run time as
//! well (python/granjam/_build.py), since its Python files may be newer than the build.
//!
//! Only the Python extension (feature `python`) is stamped: `cargo test` and `cargo
//! bench` builds carry no stamp and so are not rebuilt after every commit.

use std::path::Path;
use std::process::Command;

/// `git ARGS` run in the crate's folder: its trimmed stdout (maybe empty), or None when
/// git is missing, the folder is no checkout (a source distribution) or the command fails.
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).current_dir(dir).output().ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8(out.stdout).ok()?.trim().to_owned())
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=GRANJAM_GIT_COMMIT");
    if std::env::var_os("CARGO_FEATURE_PYTHON").is_none() {
        return;
    }
    let dir = std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    // A packager building outside a checkout may name the commit itself.
    let commit = std::env::var("GRANJAM_GIT_COMMIT").ok().filter(|c| !c.is_empty());
    let from_git = commit.is_none();
    let commit = commit.or_else(|| git(&dir, &["rev-parse", "HEAD"]).filter(|c| !c.is_empty()));
    let Some(commit) = commit else {
        return; // no checkout: build_info() reports None
    };
    println!("cargo:rustc-env=GRANJAM_GIT_COMMIT={commit}");
    if !from_git {
        return; // the dirty flag is unknown
    }
    // Tracked files that differ from HEAD (untracked files are not part of the build).
    if let Some(status) = git(&dir, &["status", "--porcelain", "--untracked-files=no"]) {
        println!("cargo:rustc-env=GRANJAM_GIT_DIRTY={}", !status.is_empty());
    }
    // Rerun when HEAD moves (a commit, a checkout, a ref packed) or files are staged (the
    // index). An edit that is not staged leaves the index as it is, so the dirty flag is
    // the state when this script last ran. Only files that exist are watched: cargo
    // reruns the script on every build for a path that is missing.
    let mut watched = vec!["HEAD".to_owned(), "packed-refs".to_owned(), "index".to_owned()];
    watched.extend(git(&dir, &["symbolic-ref", "-q", "HEAD"]).filter(|r| !r.is_empty()));
    for name in watched {
        if let Some(path) = git(&dir, &["rev-parse", "--git-path", &name]) {
            let path = dir.join(path);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
}
