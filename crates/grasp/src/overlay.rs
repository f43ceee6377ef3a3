//! The grasp's figure: each view with the searched epipolar curve, the
//! outline the correction fitted, the grasp point and the grasp frame.
//!
//! Colours: epipolar curve yellow, fitted outline cyan, grasp point white,
//! the corrected frame's X red, Y green, Z (the approach) blue, and the
//! model frame's approach light blue.

use drape_camera::Camera;
use drape_geom::{Point2, Point3, Real};
use drape_robot::Observation;
use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_cross_mut, draw_line_segment_mut};

use crate::{Frame, GraspPlan};

/// How long the drawn axes are, metres.
const AXIS_M: Real = 0.05;

/// The left and right figures of `plan`, drawn on `look`'s images.
pub fn grasp_figures(look: &Observation, plan: &GraspPlan) -> [RgbImage; 2] {
    let cameras = [look.rig().left(), look.rig().right()];
    [0, 1].map(|k| {
        let mut image = look.images()[k].clone();
        if k == 1 {
            polyline(&mut image, &plan.seen.epipolar_curve, Rgb([255, 220, 0]));
        }
        for p in &plan.seen.edge_pixels[k] {
            dot(&mut image, p, Rgb([0, 230, 230]));
        }
        let point = plan.point_in_world;
        axes(&mut image, cameras[k], &point, &plan.corrected_frame);
        let z = plan.model_frame.axis(2);
        segment(
            &mut image,
            cameras[k],
            &point,
            &(point + z * AXIS_M),
            Rgb([140, 190, 255]),
        );
        let px = plan.pixels[k];
        draw_cross_mut(
            &mut image,
            Rgb([255, 255, 255]),
            px.x.round() as i32,
            px.y.round() as i32,
        );
        image
    })
}

fn axes(image: &mut RgbImage, camera: &Camera, at: &Point3, frame: &Frame) {
    let colours = [Rgb([230, 40, 40]), Rgb([40, 200, 40]), Rgb([40, 90, 255])];
    for (k, colour) in colours.into_iter().enumerate() {
        segment(image, camera, at, &(at + frame.axis(k) * AXIS_M), colour);
    }
}

fn segment(image: &mut RgbImage, camera: &Camera, a: &Point3, b: &Point3, colour: Rgb<u8>) {
    if let (Some(p), Some(q)) = (camera.project(a), camera.project(b)) {
        for offset in [-0.5, 0.5] {
            draw_line_segment_mut(
                image,
                ((p.x + offset) as f32, p.y as f32),
                ((q.x + offset) as f32, q.y as f32),
                colour,
            );
        }
    }
}

fn polyline(image: &mut RgbImage, points: &[Point2], colour: Rgb<u8>) {
    for pair in points.windows(2) {
        draw_line_segment_mut(
            image,
            (pair[0].x as f32, pair[0].y as f32),
            (pair[1].x as f32, pair[1].y as f32),
            colour,
        );
    }
}

fn dot(image: &mut RgbImage, p: &Point2, colour: Rgb<u8>) {
    let (u, v) = (p.x.round() as i64, p.y.round() as i64);
    if u >= 0 && v >= 0 && (u as u32) < image.width() && (v as u32) < image.height() {
        image.put_pixel(u as u32, v as u32, colour);
    }
}
