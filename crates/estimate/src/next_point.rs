//! Step 5, the point to hold next: the observed edge point nearest a target
//! part (a shoulder) when the part is easy to grasp in the model's
//! appearance, else the lowest point of the observed region.

use drape_geom::{NodeId, Point2, Real};
use drape_imaging::Mask;

use crate::appearance::Appearance;
use crate::result::{NextPoint, PointKind};

/// Step 5 (iv): the observed edge point nearest a graspable target part,
/// else the lowest observed point; `None` when the observed region is empty.
/// `targets` are the parts not already held; `triangles` are the
/// appearance's.
pub fn next_point(
    adjusted: &Appearance,
    observed: &Mask,
    boundary: &[(usize, usize)],
    targets: &[(String, usize)],
    triangles: &[[usize; 3]],
    concave_margin_px: Real,
) -> Option<NextPoint> {
    let graspable = targets
        .iter()
        .filter(|(_, node)| {
            !adjusted.concave(*node, concave_margin_px) && !adjusted.overlapped(*node, triangles)
        })
        .min_by(|a, b| {
            adjusted.nodes_px[a.1]
                .y
                .total_cmp(&adjusted.nodes_px[b.1].y)
        });
    if let Some((part, node)) = graspable {
        let p = adjusted.nodes_px[*node];
        if let Some(&(u, v)) = boundary.iter().min_by(|a, b| {
            let da = (a.0 as Real - p.x).powi(2) + (a.1 as Real - p.y).powi(2);
            let db = (b.0 as Real - p.x).powi(2) + (b.1 as Real - p.y).powi(2);
            da.total_cmp(&db)
        }) {
            return Some(NextPoint {
                pixel: Point2::new(u as Real, v as Real),
                kind: PointKind::TargetPart {
                    part: part.clone(),
                    node: NodeId::from_index(*node),
                },
            });
        }
    }
    Some(NextPoint {
        pixel: lowest_point(observed)?,
        kind: PointKind::LowestPoint,
    })
}

/// The middle of the lowest row of a mask; `None` for an empty mask.
pub fn lowest_point(mask: &Mask) -> Option<Point2> {
    for v in (0..mask.height()).rev() {
        let row: Vec<usize> = (0..mask.width()).filter(|&u| mask.get(u, v)).collect();
        if !row.is_empty() {
            return Some(Point2::new(row[row.len() / 2] as Real, v as Real));
        }
    }
    None
}
