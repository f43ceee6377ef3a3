//! Stamps the commit the benchmarks are built from into the binary
//! (`DRAPE_COMMIT`), so that a report names the code that ran, not whatever
//! the checkout it runs in holds by then. Tracked files changed since that
//! commit add `+changes`; without git the stamp is `unknown`.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    // No optional locks: `status` would otherwise refresh the index, which
    // this script watches.
    let out = Command::new("git")
        .arg("--no-optional-locks")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    // Any change to the sources, or a commit, stamps again.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for watched in ["crates", "Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={}", root.join(watched).display());
    }
    if let Some(git_dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        let git_dir = Path::new(&git_dir);
        let branch = git(&["symbolic-ref", "-q", "HEAD"]);
        for file in ["HEAD", "index", "packed-refs"]
            .into_iter()
            .map(String::from)
            .chain(branch)
        {
            // A missing file would make cargo run this script every build.
            let path = git_dir.join(file);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
    let changed =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    let stamp = match git(&["rev-parse", "--short", "HEAD"]) {
        Some(commit) if changed => format!("{commit}+changes"),
        Some(commit) => commit,
        None => "unknown".into(),
    };
    println!("cargo:rustc-env=DRAPE_COMMIT={stamp}");
}
