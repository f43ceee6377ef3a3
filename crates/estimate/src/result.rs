//! What the estimate finds: every candidate in every view with its scores
//! and why it was dropped, the decision, and where the part to hold next is
//! seen. Timings are kept apart ([`Timings`]), so two estimates of the same
//! look compare equal.

use drape_garment::{HoldSpec, Style};
use drape_geom::{NodeId, Point2, Point3, Real};
use drape_predict::{Mirror, StateKey};
use serde::Serialize;

use crate::appearance::{Adjustment, Appearance};

/// What kind of point the next point is.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PointKind {
    /// The observed edge point nearest a graspable target part.
    TargetPart {
        /// The part's name.
        part: String,
        /// Its node.
        node: NodeId,
    },
    /// The lowest point of the observed region.
    LowestPoint,
}

impl std::fmt::Display for PointKind {
    /// Its part's name, or "the lowest point".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PointKind::TargetPart { part, .. } => f.write_str(part),
            PointKind::LowestPoint => f.write_str("the lowest point"),
        }
    }
}

/// The point to hold next, in one image.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NextPoint {
    /// Pixel `(u, v)` (`[u, v]` in files).
    pub pixel: Point2,
    /// What it is.
    #[serde(flatten)]
    pub kind: PointKind,
}

/// The point to hold next, seen in both views: one named point and its
/// stereo pair of pixels.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SeenPoint {
    /// What it is.
    #[serde(flatten)]
    pub kind: PointKind,
    /// Its pixel in the left and right image; `None` in a view that did
    /// not reach the decided state.
    pub pixels: [Option<Point2>; 2],
}

/// Where the decided state's next point is seen.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "agreement", rename_all = "snake_case")]
pub enum NextTarget {
    /// Both views name the same point (or only one view reached the state).
    Agreed(SeenPoint),
    /// The views name different points (one the lowest point, the other a
    /// shoulder, say): there is no stereo pair to act on.
    Disagree {
        /// The left view's.
        left: NextPoint,
        /// The right view's.
        right: NextPoint,
    },
}

impl NextTarget {
    /// The two views' points of the decided state, as one target.
    pub fn of(points: [Option<NextPoint>; 2]) -> Option<NextTarget> {
        match points {
            [None, None] => None,
            [Some(left), Some(right)] if left.kind != right.kind => {
                Some(NextTarget::Disagree { left, right })
            }
            [left, right] => {
                let kind = left.as_ref().or(right.as_ref())?.kind.clone();
                Some(NextTarget::Agreed(SeenPoint {
                    kind,
                    pixels: [left.map(|p| p.pixel), right.map(|p| p.pixel)],
                }))
            }
        }
    }

    /// The point in view `k` (0 left, 1 right), if that view has one.
    pub fn in_view(&self, k: usize) -> Option<NextPoint> {
        match self {
            NextTarget::Agreed(seen) => seen.pixels[k].map(|pixel| NextPoint {
                pixel,
                kind: seen.kind.clone(),
            }),
            NextTarget::Disagree { left, right } => Some([left, right][k].clone()),
        }
    }
}

/// The contour-consistency check around the next point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Consistency {
    /// Intersection over union of the silhouettes in the window.
    pub iou: Real,
    /// Whether it passed (or was waived).
    pub consistent: bool,
    /// Whether the check was waived: the extended procedure does not check a
    /// state drawn from a surface at the lowest point.
    pub waived: bool,
}

/// Why a candidate was dropped. `estimate.json` writes it as its sentence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dropped {
    /// A node of the state lies behind the camera: it cannot be drawn.
    BehindCamera,
    /// Step 2: the model's vertical length below the grip is this many
    /// times the observed one, out of the tolerance.
    Length {
        /// Model length over observed length.
        ratio: Real,
    },
    /// The depth mirror of a state not among the view's
    /// [`crate::MIRRORS_SCORED`] best by R: not scored.
    MirrorNotScored,
    /// Step 6: the silhouettes disagree near the next point.
    Inconsistent {
        /// Their intersection over union in the window.
        iou: Real,
    },
}

impl std::fmt::Display for Dropped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Dropped::BehindCamera => write!(f, "a node is behind the camera"),
            Dropped::Length { ratio } => write!(f, "vertical length {ratio:.2} times the observed"),
            Dropped::MirrorNotScored => write!(
                f,
                "depth mirror not scored: its state is not among the best {} by R",
                crate::MIRRORS_SCORED
            ),
            Dropped::Inconsistent { iou } => {
                write!(f, "contour inconsistent near the next point (IoU {iou:.2})")
            }
        }
    }
}

impl Serialize for Dropped {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// One candidate state in one view.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// Index into the prediction set.
    pub index: usize,
    /// The hold.
    pub held: HoldSpec,
    /// As simulated, or its depth mirror (written as the bool
    /// `"mirrored"`).
    #[serde(rename = "mirrored")]
    pub mirror: Mirror,
    /// Why it was dropped, if it was.
    pub dropped: Option<Dropped>,
    /// Model length below the grip over the observed one, once step 2
    /// reached the candidate.
    pub length_ratio: Option<Real>,
    /// The adjustment of step 3.
    pub adjustment: Adjustment,
    /// The overlap ratio R (0 to 2), after adjustment.
    pub r: Real,
    /// The extended procedure's stereo cue, left view only: the mean
    /// difference, metres, between the observed depth of the silhouette's
    /// edges and this appearance's ([`crate::edge_depth::edge_depth_error`]).
    pub edge_depth_error_m: Option<Real>,
    /// The next point, if step 5 reached this candidate.
    pub next_point: Option<NextPoint>,
    /// The consistency check, if step 6 reached this candidate.
    pub consistency: Option<Consistency>,
}

impl Candidate {
    /// A candidate no step has reached yet.
    pub fn unscored(index: usize, held: HoldSpec, mirror: Mirror) -> Candidate {
        Candidate {
            index,
            held,
            mirror,
            dropped: None,
            length_ratio: None,
            adjustment: Adjustment::NONE,
            r: 0.0,
            edge_depth_error_m: None,
            next_point: None,
            consistency: None,
        }
    }

    /// Its state and mirror.
    pub fn key(&self) -> StateKey {
        StateKey {
            index: self.index,
            mirror: self.mirror,
        }
    }
}

/// The result in one view.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewEstimate {
    /// The holding point's pixel; `None` when the view does not see it.
    pub grip_px: Option<Point2>,
    /// Pixels in the observed region (0 if none).
    pub region_pixels: usize,
    /// Why no region was found, if so.
    pub no_region: Option<String>,
    /// Candidates ranked ([`crate::ranking::rank_candidates`]), those
    /// dropped before R (length, behind the camera) last; one that failed
    /// the consistency check keeps its rank and says why in `dropped`.
    pub candidates: Vec<Candidate>,
    /// Index (into `candidates`) of the one chosen in this view.
    pub chosen: Option<usize>,
}

/// The state decided on, and what later stages need of it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Chosen {
    /// Index into the prediction set.
    pub index: usize,
    /// Its hold.
    pub held: HoldSpec,
    /// As simulated, or its depth mirror, whichever fits better (written
    /// as the bool `"mirrored"`).
    #[serde(rename = "mirrored")]
    pub mirror: Mirror,
    /// The point to hold next, in both views; `None` when neither view
    /// reached the state in steps 5 and 6.
    pub next: Option<NextTarget>,
}

impl Chosen {
    /// Its state and mirror.
    pub fn key(&self) -> StateKey {
        StateKey {
            index: self.index,
            mirror: self.mirror,
        }
    }
}

/// The decided state's shape as the first look saw it, so that later
/// stages (the grasp) need not place and adjust it again.
#[derive(Clone, Debug, PartialEq)]
pub struct ChosenShape {
    /// The predicted shape's drawn points (its nodes, node k at index
    /// k − 1, then its surface's vertices if it has one) placed at the first
    /// gripper, world frame, as simulated or its depth mirror as decided
    /// ([`Chosen::mirror`]).
    pub points_in_world: Vec<Point3>,
    /// Its appearance in the left and right view as adjusted there (step
    /// 3), where the view kept it.
    pub adjusted: [Option<Appearance>; 2],
}

/// The combined decision.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Decision {
    /// The state decided on; `None` when there is no decision.
    pub chosen: Option<Chosen>,
    /// 0 to 1: the posterior probability that the garment is held within
    /// half an edge of the chosen hold.
    pub confidence: Real,
    /// Why.
    pub reason: String,
}

/// Everything the estimate found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateEstimate {
    /// The procedure run.
    pub procedure: crate::Procedure,
    /// Left and right results of the first look.
    pub views: [ViewEstimate; 2],
    /// Left and right results of each further look: candidates scored and
    /// ranked, none chosen.
    pub further_looks: Vec<[ViewEstimate; 2]>,
    /// The decision.
    pub decision: Decision,
    /// The decided state's shape, placed and adjusted; `None` without a
    /// decision.
    #[serde(skip)]
    pub shape: Option<ChosenShape>,
    /// The first look's observed regions, left and right (step 1); `None`
    /// in a view without one.
    #[serde(skip)]
    pub regions: [Option<drape_imaging::Mask>; 2],
}

/// Seconds per step of one estimate, summed over every view of every look.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Step 1.
    pub observed_region: Real,
    /// Projecting the states into the views.
    pub model_appearance: Real,
    /// Step 2.
    pub selection: Real,
    /// Step 3.
    pub adjustment: Real,
    /// Step 4's R.
    pub overlap_ratio: Real,
    /// The extended procedure's stereo edge depth.
    pub edge_depth: Real,
    /// Step 4's ranking (with the posterior).
    pub ranking: Real,
    /// Steps 5 and 6.
    pub next_point_and_consistency: Real,
    /// Step 7.
    pub synthesis: Real,
}

impl Timings {
    /// Every step's name and seconds, in the order they run.
    pub fn steps(&self) -> [(&'static str, Real); 9] {
        [
            ("observed_region", self.observed_region),
            ("model_appearance", self.model_appearance),
            ("selection", self.selection),
            ("adjustment", self.adjustment),
            ("overlap_ratio", self.overlap_ratio),
            ("edge_depth", self.edge_depth),
            ("ranking", self.ranking),
            (
                "next_point_and_consistency",
                self.next_point_and_consistency,
            ),
            ("synthesis", self.synthesis),
        ]
    }

    /// The sum of every step.
    pub fn total(&self) -> Real {
        self.steps().iter().map(|(_, s)| s).sum()
    }
}

/// Runs `f`, adding its wall time to `seconds`.
pub(crate) fn timed<T>(seconds: &mut Real, f: impl FnOnce() -> T) -> T {
    let start = std::time::Instant::now();
    let out = f();
    *seconds += start.elapsed().as_secs_f64();
    out
}

/// Bad input to the estimate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimateError {
    /// No look was given.
    #[error("no observation to estimate from")]
    NoLook,
    /// The grip is in neither image.
    #[error("the first gripper is outside both images (or behind the cameras)")]
    GripNotVisible,
    /// The prediction set is for another garment style.
    #[error("the prediction set is for a {set}, but the garment is a {garment}")]
    StyleMismatch {
        /// The set's style.
        set: Style,
        /// The garment's.
        garment: Style,
    },
    /// Something is wrong with a further look (numbered from 2, the first
    /// look being 1).
    #[error("look {look}: {error}")]
    InLook {
        /// Its number.
        look: usize,
        /// What is wrong.
        error: Box<EstimateError>,
    },
    /// The prediction set was made for other sizes than the garment's.
    #[error(
        "the prediction set is for {size} = {set:.3} m, but the garment file says {garment:.3} m: give the set of this garment"
    )]
    SizeMismatch {
        /// The size's name.
        size: String,
        /// The set's value, metres.
        set: Real,
        /// The garment's, metres.
        garment: Real,
    },
    /// The prediction set is unusable.
    #[error("the prediction set: {0}")]
    Prediction(String),
    /// A look is taken from where an earlier one was.
    #[error(
        "look {look} is look {of} again (the cameras see the grip from the same place): give a look after the gripper turned the garment, or leave it out"
    )]
    RepeatedLook {
        /// Its number (1-based).
        look: usize,
        /// The earlier look's.
        of: usize,
    },
    /// The left and right images look swapped.
    #[error(
        "the left and right images look swapped: the garment moves {observed_px:.0} px from left to right image, but the rig moves the grip {expected_px:.0} px; give the left camera's image as the left one"
    )]
    SwappedViews {
        /// The region's horizontal move, pixels.
        observed_px: Real,
        /// The grip's.
        expected_px: Real,
    },
    /// The left and right images are one image, pixel for pixel: two
    /// cameras a baseline apart never see the same picture.
    #[error(
        "the left and right images are the same image, pixel for pixel: give the right camera's image as the right one"
    )]
    SameImage,
    /// A target part does not exist.
    #[error("the {style} has no part {part:?}")]
    UnknownPart {
        /// The style.
        style: Style,
        /// The name.
        part: String,
    },
}
