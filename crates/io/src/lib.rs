//! Every file format drape reads or writes. Each reader validates what it
//! reads and names the offending field in its error; nothing here panics on
//! user input.
//!
//! A function given a file or a folder takes it as `impl AsRef<Path>` (a
//! `&Path`, a `PathBuf`, a `&str`), an optional one as `Option<&Path>`;
//! so does a function given a file's content that names the file in its
//! errors (`parse_pose(path, text)`, `garment_from_value(path, value)`).
//! An argument that is not one path stays text: a rig `spec`
//! ([`rig::read_rig`], where a comma joins two files) or the name of a
//! depth map that came from no file ([`depth::check_depth`]). Errors name a
//! file as its `Path::display` shows it.
//!
//! Every JSON file is written through [`file_error::write_json_file`]:
//! pretty-printed (the twin shapes' cache on one line), with a final
//! newline, its folder created. [`file_error::write_json`] is it with the
//! [`file_error::FileError`] of the garment, prediction and record files;
//! rigs, poses and the competition's calibration files map the same
//! writer's error to `rig::RigFileError`. The OpenCV and ROS YAML writers
//! keep their own text, written by the same folder-creating write.

pub mod bench;
pub mod cloth_competition;
pub mod depth;
pub mod estimate;
pub mod file_error;
pub mod garment;
pub mod grasp;
pub mod image;
pub mod look;
pub mod opencv;
pub mod pattern;
pub mod pose;
pub mod prediction;
pub mod prediction_cache;
pub mod rig;
pub mod rig_points;
mod rig_value;
pub mod ros;
pub mod twins;
