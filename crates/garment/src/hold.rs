//! Where a garment is held: `node:N`, `mid:N-M` or `uv:U,V`.

use std::fmt;
use std::str::FromStr;

use drape_geom::{NodeId, Point2, Real};

use crate::GarmentModel;

/// A point of the garment to hold, as users write it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HoldSpec {
    /// At node N (1-based).
    Node(NodeId),
    /// Midway between two adjacent nodes.
    Mid(NodeId, NodeId),
    /// At a point of the flat layout, metres.
    Uv(Point2),
}

impl FromStr for HoldSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<HoldSpec, String> {
        let bad = || format!("hold {s:?} is not node:N, mid:N-M or uv:U,V");
        let (kind, rest) = s.split_once(':').ok_or_else(bad)?;
        let node = |t: &str| -> Result<NodeId, String> {
            match t.trim().parse::<u32>() {
                Ok(n) if n >= 1 => Ok(NodeId(n)),
                _ => Err(format!(
                    "hold {s:?}: {t:?} is not a node number (1, 2, ...)"
                )),
            }
        };
        match kind {
            "node" => Ok(HoldSpec::Node(node(rest)?)),
            "mid" => {
                let (a, b) = rest.split_once('-').ok_or_else(bad)?;
                Ok(HoldSpec::Mid(node(a)?, node(b)?))
            }
            "uv" => {
                let (u, v) = rest.split_once(',').ok_or_else(bad)?;
                let coordinate = |t: &str| t.trim().parse::<Real>().ok().filter(|x| x.is_finite());
                match (coordinate(u), coordinate(v)) {
                    (Some(u), Some(v)) => Ok(HoldSpec::Uv(Point2::new(u, v))),
                    _ => Err(bad()),
                }
            }
            _ => Err(bad()),
        }
    }
}

impl fmt::Display for HoldSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HoldSpec::Node(n) => write!(f, "node:{n}"),
            HoldSpec::Mid(a, b) => write!(f, "mid:{a}-{b}"),
            HoldSpec::Uv(p) => write!(f, "uv:{},{}", p.x, p.y),
        }
    }
}

/// A hold is written as users write it (`"node:10"`), in every file.
impl serde::Serialize for HoldSpec {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for HoldSpec {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<HoldSpec, D::Error> {
        let text = <std::borrow::Cow<'de, str>>::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

impl HoldSpec {
    /// The state the paper names a hold by: its node, or the first of its
    /// two nodes for a hold between them; `None` for a point of the layout.
    pub fn state(&self) -> Option<NodeId> {
        match self {
            HoldSpec::Node(n) | HoldSpec::Mid(n, _) => Some(*n),
            HoldSpec::Uv(_) => None,
        }
    }

    /// A hold at every node of `model`, in node order.
    pub fn every_node(model: &GarmentModel) -> impl Iterator<Item = HoldSpec> {
        (0..model.nodes.len()).map(|i| HoldSpec::Node(NodeId::from_index(i)))
    }

    /// A hold midway along every pair of adjacent nodes of `model`, in the
    /// order of [`GarmentModel::adjacent_pairs`].
    pub fn every_midpoint(model: &GarmentModel) -> impl Iterator<Item = HoldSpec> {
        model
            .adjacent_pairs()
            .into_iter()
            .map(|(a, b)| HoldSpec::Mid(a, b))
    }

    /// The held point as weights over the model's nodes (0-based indices),
    /// positive and summing to one; an error names what does not exist.
    pub fn weights(&self, model: &GarmentModel) -> Result<Vec<(usize, Real)>, String> {
        let count = model.nodes.len();
        let check = |n: NodeId| {
            (n.index() < count)
                .then_some(n.index())
                .ok_or_else(|| format!("hold {self}: the {} has nodes 1 to {count}", model.style))
        };
        match *self {
            HoldSpec::Node(n) => Ok(vec![(check(n)?, 1.0)]),
            HoldSpec::Mid(a, b) => {
                let (a, b) = (check(a)?, check(b)?);
                let adjacent = model
                    .adjacent_pairs()
                    .iter()
                    .any(|&(p, q)| (p.index(), q.index()) == (a.min(b), a.max(b)));
                if !adjacent {
                    return Err(format!(
                        "hold {self}: nodes {} and {} are not adjacent",
                        a + 1,
                        b + 1
                    ));
                }
                Ok(vec![(a, 0.5), (b, 0.5)])
            }
            HoldSpec::Uv(p) => model
                .triangles
                .iter()
                .find_map(|&[a, b, c]| {
                    let (pa, pb, pc) = (model.nodes[a], model.nodes[b], model.nodes[c]);
                    let area = (pb - pa).perp(&(pc - pa));
                    let wa = (pb - p).perp(&(pc - p)) / area;
                    let wb = (pc - p).perp(&(pa - p)) / area;
                    let wc = 1.0 - wa - wb;
                    let eps = -1e-9;
                    (wa >= eps && wb >= eps && wc >= eps).then(|| {
                        [(a, wa), (b, wb), (c, wc)]
                            .into_iter()
                            .filter(|&(_, w)| w > 1e-12)
                            .collect()
                    })
                })
                .ok_or_else(|| format!("hold {self}: the point is not on the garment")),
        }
    }

    /// The held point in the flat layout.
    pub fn layout_point(&self, model: &GarmentModel) -> Result<Point2, String> {
        let weights = self.weights(model)?;
        Ok(Point2::from(
            weights
                .iter()
                .map(|&(i, w)| model.nodes[i].coords * w)
                .sum::<nalgebra::Vector2<Real>>(),
        ))
    }

    /// The hold's left-right mirror on `model` (its [`GarmentModel::mirror`]
    /// nodes); a hold on the middle line is its own mirror. A midpoint
    /// names its lower node first, as [`HoldSpec::every_midpoint`] does, and
    /// a layout point is reflected across the middle line `x = 0`.
    pub fn mirrored(&self, model: &GarmentModel) -> HoldSpec {
        let m = |n: NodeId| model.mirror.get(n.index()).copied().unwrap_or(n);
        match *self {
            HoldSpec::Node(n) => HoldSpec::Node(m(n)),
            HoldSpec::Mid(a, b) => {
                let (a, b) = (m(a), m(b));
                HoldSpec::Mid(a.min(b), a.max(b))
            }
            HoldSpec::Uv(p) => HoldSpec::Uv(Point2::new(-p.x, p.y)),
        }
    }

    /// Whether two holds are at most half a model edge apart along the
    /// edges: the same hold, or a node and the midpoint of one of its edges.
    /// A state estimated at one is right for a garment held at the other.
    pub fn within_half_edge(&self, other: &HoldSpec) -> bool {
        match (*self, *other) {
            (HoldSpec::Node(n), HoldSpec::Mid(a, b)) | (HoldSpec::Mid(a, b), HoldSpec::Node(n)) => {
                n == a || n == b
            }
            (a, b) => a == b,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GarmentSpec, Style};

    #[test]
    fn every_node_and_every_midpoint_are_valid_distinct_holds() {
        let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
        let holds: Vec<HoldSpec> = HoldSpec::every_node(&model)
            .chain(HoldSpec::every_midpoint(&model))
            .collect();
        assert_eq!(holds.len(), 20 + model.adjacent_pairs().len());
        for (k, hold) in holds.iter().enumerate() {
            assert!(hold.weights(&model).is_ok(), "{hold}");
            // Written and read back, and unlike every other.
            assert_eq!(hold.to_string().parse::<HoldSpec>().unwrap(), *hold);
            assert!(holds[..k].iter().all(|h| h != hold), "{hold} twice");
        }
    }

    #[test]
    fn half_an_edge_either_way_and_nothing_further() {
        let near = |a: &str, b: &str| {
            let (a, b): (HoldSpec, HoldSpec) = (a.parse().unwrap(), b.parse().unwrap());
            assert_eq!(a.within_half_edge(&b), b.within_half_edge(&a), "symmetric");
            a.within_half_edge(&b)
        };
        assert!(near("node:3", "node:3") && near("mid:3-6", "mid:3-6"));
        assert!(near("mid:3-6", "node:3") && near("mid:3-6", "node:6"));
        // A full edge or more apart.
        assert!(!near("node:3", "node:6"));
        assert!(!near("mid:3-6", "mid:3-17"));
        assert!(!near("node:1", "mid:3-6"));
        assert!(!near("uv:0.1,0.2", "node:1") && near("uv:0.1,0.2", "uv:0.1,0.2"));
    }
}
