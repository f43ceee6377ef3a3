//! Which of a predicted shape's two depth readings: as simulated, or its
//! depth mirror.

use drape_geom::Real;
use serde::{Deserialize, Serialize};

/// A predicted shape as simulated, or its **depth mirror**: the shape
/// reflected front to back through the grip plane (the plane through the
/// held point perpendicular to the view direction, the grip frame's Y), so
/// `y → −y` in the grip frame ([`crate::PredictedState::place`]). One camera
/// view cannot tell the two apart (under weak perspective they look the
/// same), so the estimate scores both and Section V keeps one.
///
/// Ordered as the `bool` it replaces (`false < true`): the shape as
/// simulated first, in [`Mirror::BOTH`] and wherever rankings break ties on
/// it. Files write it as that bool, under the key `"mirrored"` (`true` for
/// the depth mirror; serde's `into`/`from` `bool`), and read it back from
/// the bool.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(into = "bool", from = "bool")]
pub enum Mirror {
    /// The shape as the model simulated it.
    AsSimulated,
    /// The shape reflected through the grip plane: `y → −y` in the grip
    /// frame.
    DepthMirror,
}

impl Mirror {
    /// Both, the shape as simulated first.
    pub const BOTH: [Mirror; 2] = [Mirror::AsSimulated, Mirror::DepthMirror];

    /// Whether this is the depth mirror.
    pub fn is_mirrored(self) -> bool {
        self == Mirror::DepthMirror
    }

    /// Its place in [`Mirror::BOTH`] (0 as simulated, 1 the depth mirror),
    /// for the `[_; 2]` arrays that hold something of both.
    pub fn index(self) -> usize {
        usize::from(self.is_mirrored())
    }

    /// The other one.
    pub fn other(self) -> Mirror {
        match self {
            Mirror::AsSimulated => Mirror::DepthMirror,
            Mirror::DepthMirror => Mirror::AsSimulated,
        }
    }

    /// The factor of a grip-frame `y` when placing the shape: 1 as
    /// simulated, −1 for the depth mirror.
    pub(crate) fn y_sign(self) -> Real {
        match self {
            Mirror::AsSimulated => 1.0,
            Mirror::DepthMirror => -1.0,
        }
    }
}

/// `true` is the depth mirror, as files write it.
impl From<bool> for Mirror {
    fn from(mirrored: bool) -> Mirror {
        if mirrored {
            Mirror::DepthMirror
        } else {
            Mirror::AsSimulated
        }
    }
}

/// `true` for the depth mirror, as files write it.
impl From<Mirror> for bool {
    fn from(mirror: Mirror) -> bool {
        mirror.is_mirrored()
    }
}

/// A state of a prediction set as the estimate scores it: its index into
/// [`crate::PredictionSet::states`] and which depth reading. Ordered by
/// index, then mirror, so a map keyed by it iterates as one keyed by
/// `(index, mirrored)` would.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct StateKey {
    /// Index into the prediction set.
    pub index: usize,
    /// As simulated, or its depth mirror.
    pub mirror: Mirror,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_and_serialises_as_the_bool_it_replaces() {
        assert!(Mirror::AsSimulated < Mirror::DepthMirror);
        assert!(!Mirror::AsSimulated.is_mirrored() && Mirror::DepthMirror.is_mirrored());
        for (k, mirror) in Mirror::BOTH.into_iter().enumerate() {
            let mirrored = k == 1;
            assert_eq!(mirror.index(), k);
            assert_eq!(mirror, Mirror::from(mirrored));
            assert_eq!(mirror.other(), Mirror::from(!mirrored));
            assert_eq!(
                serde_json::to_string(&mirror).unwrap(),
                serde_json::to_string(&mirrored).unwrap()
            );
            let read: Mirror = serde_json::from_str(&mirrored.to_string()).unwrap();
            assert_eq!(read, mirror);
        }
        // Keys sort as (index, mirrored) tuples do.
        let mut keys = Vec::new();
        let mut tuples = Vec::new();
        for index in [2, 0, 1] {
            for mirrored in [true, false] {
                keys.push(StateKey {
                    index,
                    mirror: mirrored.into(),
                });
                tuples.push((index, mirrored));
            }
        }
        keys.sort();
        tuples.sort();
        let as_tuples: Vec<(usize, bool)> = keys
            .iter()
            .map(|k| (k.index, k.mirror.is_mirrored()))
            .collect();
        assert_eq!(as_tuples, tuples);
    }
}
