//! Output folders written whole or not at all.
//!
//! A command writes its files into a staging folder beside the output
//! folder and moves them in only once every one is written
//! ([`Staged::commit`]); files of a previous run that this run does not
//! write are removed then. So a refused or failed run creates no output
//! folder and leaves a previous run's outputs as they were, complete, and
//! never a mix of old and new files.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// Refuses, before a long run, an output path that cannot be a folder;
/// creates nothing.
pub fn check_output_folder(flag: &str, dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        bail!("{flag} {}: is a file, not a folder", dir.display());
    }
    if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
        bail!(
            "{flag} {}: {} is a file, not a folder: give a path in a folder",
            dir.display(),
            file.display()
        );
    }
    Ok(())
}

/// A staging folder for the output folder `target`, removed on drop unless
/// committed.
pub struct Staged {
    flag: &'static str,
    target: PathBuf,
    staging: PathBuf,
}

impl Staged {
    /// Creates the staging folder beside `target` (and `target`'s parent
    /// folders).
    pub fn begin(flag: &'static str, target: &Path) -> Result<Staged> {
        check_output_folder(flag, target)?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let cannot = |e: std::io::Error| {
            anyhow::anyhow!("{flag} {}: cannot create the folder: {e}", target.display())
        };
        drape_io::file_error::create_folder(&parent).map_err(cannot)?;
        if staging.exists() {
            // Left by a killed run with the same process id.
            std::fs::remove_dir_all(&staging).map_err(cannot)?;
        }
        std::fs::create_dir(&staging).map_err(cannot)?;
        Ok(Staged {
            flag,
            target: target.to_path_buf(),
            staging,
        })
    }

    /// Where to write the files.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves every staged file into the output folder, first removing the
    /// files there that `ours` says a previous run wrote and this one did
    /// not (another file of the folder is kept).
    pub fn commit(self, ours: impl Fn(&str) -> bool) -> Result<()> {
        let context = || format!("{} {}", self.flag, self.target.display());
        if !self.target.exists() {
            return std::fs::rename(&self.staging, &self.target).with_context(context);
        }
        let names = |dir: &Path| -> Result<Vec<String>> {
            let mut names = Vec::new();
            for entry in std::fs::read_dir(dir).with_context(context)? {
                names.push(
                    entry
                        .with_context(context)?
                        .file_name()
                        .to_string_lossy()
                        .into(),
                );
            }
            Ok(names)
        };
        let new = names(&self.staging)?;
        let remove = |path: &Path| match path.is_dir() {
            true => std::fs::remove_dir_all(path),
            false => std::fs::remove_file(path),
        };
        for old in names(&self.target)? {
            let path = self.target.join(&old);
            // A folder of the same name as a new one cannot be renamed
            // over, so it goes too when it is ours.
            if ours(&old) && (!new.contains(&old) || path.is_dir()) {
                remove(&path).with_context(context)?;
            }
        }
        for name in &new {
            std::fs::rename(self.staging.join(name), self.target.join(name))
                .with_context(context)?;
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // Nothing to do when committed by renaming; otherwise the partial
        // files go. A failure here leaves a hidden folder, not an error.
        let _ = std::fs::remove_dir_all(&self.staging);
    }
}

/// Whether `name` is a file `drape estimate` or `drape grasp` writes.
pub fn estimate_file(name: &str) -> bool {
    matches!(name, "estimate.json" | "grasp.json" | "grasp_pose.json")
        || (name.ends_with(".png")
            && (name.contains("overlay_")
                || name.contains("candidates_")
                || name.starts_with("grasp_")))
}

/// Whether `name` is a file or folder of a scene folder (`drape scene`'s,
/// and the estimate and grasp folders made of it, stale once the scene is
/// new).
pub fn scene_file(name: &str) -> bool {
    let look = name
        .strip_prefix("look_")
        .is_some_and(|n| n.parse::<u32>().is_ok());
    look || matches!(
        name,
        "left.png"
            | "right.png"
            | "rig.json"
            | "grip.json"
            | "garment.json"
            | "truth.json"
            | "estimate"
            | "grasp"
    )
}

/// Whether `name` is a file `drape predict` writes.
pub fn prediction_file(name: &str) -> bool {
    matches!(name, "prediction.json" | "prediction.svg")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dropped_stage_leaves_nothing_and_a_commit_replaces_only_our_files() {
        let tmp = tempfile::Builder::new()
            .prefix("drape-output-stage-")
            .tempdir()
            .unwrap();
        let dir = tmp.path();
        let out = dir.join("out");
        let stage = Staged::begin("--out", &out).unwrap();
        std::fs::write(stage.path().join("estimate.json"), "1").unwrap();
        drop(stage);
        assert_eq!(std::fs::read_dir(dir).unwrap().count(), 0);

        let stage = Staged::begin("--out", &out).unwrap();
        std::fs::write(stage.path().join("estimate.json"), "1").unwrap();
        std::fs::write(stage.path().join("look2_overlay_left.png"), "1").unwrap();
        stage.commit(estimate_file).unwrap();
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        // A rerun with one look: the second look's figure is stale.
        let stage = Staged::begin("--out", &out).unwrap();
        std::fs::write(stage.path().join("estimate.json"), "2").unwrap();
        stage.commit(estimate_file).unwrap();
        let mut names: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["estimate.json", "notes.txt"]);
        assert_eq!(
            std::fs::read_to_string(out.join("estimate.json")).unwrap(),
            "2"
        );
        assert_eq!(
            std::fs::read_dir(dir).unwrap().count(),
            1,
            "a stage is left"
        );
    }
}
