//! Every file format drape reads or writes. Each reader validates what it
//! reads and names the offending field in its error; nothing here panics on
//! user input.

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
