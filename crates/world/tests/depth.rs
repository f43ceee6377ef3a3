//! The cell's depth sensor (`drape_world::depth`) on depth maps whose
//! answers are worked by hand, and on the cell: its colour images are the
//! same with the sensor depth as without.

use drape_camera::Intrinsics;
use drape_garment::{GarmentSpec, HoldSpec, NodeId, Style};
use drape_robot::Robot;
use drape_world::Cell;
use drape_world::depth::{DepthReading, DepthSensorParams, depth_seed, sensor_depth};
use drape_world::render::RenderParams;
use drape_world::scene::{make_scene, render_world};

mod common;

use common::coarse_towel_params;

/// The default rig's lens (640×480, 60° across: fx = 320 / tan 30° =
/// 554.26 px) and baseline (0.12 m).
fn default_lens() -> Intrinsics {
    Intrinsics::default()
}
const BASELINE_M: f64 = 0.12;

/// A `w × h` lens of the default rig's focal length, principal point centred.
fn small_lens(w: u32, h: u32) -> Intrinsics {
    let f = default_lens().fx;
    Intrinsics {
        fx: f,
        fy: f,
        cx: (w as f64 - 1.0) / 2.0,
        cy: (h as f64 - 1.0) / 2.0,
        width_px: w,
        height_px: h,
    }
}

/// The depth of the plane through (0, 0, 2) m whose normal is turned by
/// `tilt_deg` from the optical axis about the camera's vertical (+Y), at
/// every pixel of `lens`: `Z = 2 cos φ / (cos φ − sin φ · x_n)` with `x_n =
/// (u − cx) / fx`; +∞ where the ray misses it.
fn tilted_plane(lens: &Intrinsics, tilt_deg: f64) -> Vec<f64> {
    let (s, c) = tilt_deg.to_radians().sin_cos();
    let (w, h) = (lens.width_px as usize, lens.height_px as usize);
    (0..w * h)
        .map(|i| {
            let xn = ((i % w) as f64 - lens.cx) / lens.fx;
            let z = 2.0 * c / (c - s * xn);
            if z > 0.0 { z } else { f64::INFINITY }
        })
        .collect()
}

#[test]
fn noise_at_two_metres_is_intels_rms_error() {
    // RMS error = Z² · subpixel / (f · B) = 4 · 0.08 / (554.26 · 0.12) = 4.811 mm.
    let lens = default_lens();
    let expected_m = 4.0 * 0.08 / (lens.fx * BASELINE_M);
    assert!((expected_m - 0.004811).abs() < 1e-6);
    let flat = vec![2.0; 640 * 480];
    let params = DepthSensorParams::default();
    let sensor = sensor_depth(&flat, &lens, BASELINE_M, &params, 11);
    assert_eq!(sensor.count(DepthReading::Measured), 640 * 480);
    let errors: Vec<f64> = sensor
        .depth
        .pixels()
        .map(|p| f64::from(p.0[0]) - 2.0)
        .collect();
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    // Over 307 200 pixels the sample RMS is within 0.3 % of σ (its standard
    // error is σ / √(2n) = 0.13 %), the mean within 4 standard errors of 0.
    assert!(
        (rms / expected_m - 1.0).abs() < 0.003,
        "{rms} vs {expected_m}"
    );
    assert!(mean.abs() < 4.0 * expected_m / n.sqrt(), "{mean}");
    // At 4 m, four times as much.
    let far = sensor_depth(&vec![4.0; 640 * 480], &lens, BASELINE_M, &params, 11);
    let rms_far = (far.depth.pixels())
        .map(|p| (f64::from(p.0[0]) - 4.0).powi(2))
        .sum::<f64>()
        / n;
    assert!((rms_far.sqrt() / (4.0 * expected_m) - 1.0).abs() < 0.003);
}

#[test]
fn the_same_seed_gives_the_same_depth_and_another_seed_other_noise() {
    let lens = small_lens(64, 48);
    let flat = vec![2.0; 64 * 48];
    let params = DepthSensorParams::default();
    let a = sensor_depth(&flat, &lens, BASELINE_M, &params, 5);
    let b = sensor_depth(&flat, &lens, BASELINE_M, &params, 5);
    let c = sensor_depth(&flat, &lens, BASELINE_M, &params, 6);
    assert_eq!(a, b);
    assert_ne!(a.depth, c.depth);
    assert_ne!(depth_seed(5), 5);
}

#[test]
fn a_grazing_plane_gives_holes_and_a_plane_at_sixty_degrees_none() {
    // On a 64×48 lens of f = 554 px the rays are within 3.3° of the axis,
    // so a plane whose normal is 85° from the axis is seen 81.7° to 88.3°
    // from its normal everywhere: past the 80° limit. Its disparity is
    // linear in u (a plane's always is), 0.685 px per pixel, under the
    // 1 px of an edge: every pixel is a grazing hole, none an edge hole.
    let lens = small_lens(64, 48);
    let params = DepthSensorParams::default();
    let grazing = sensor_depth(&tilted_plane(&lens, 85.0), &lens, BASELINE_M, &params, 1);
    assert_eq!(grazing.count(DepthReading::GrazingHole), 64 * 48);
    assert!(grazing.depth.pixels().all(|p| p.0[0].is_nan()));
    // At 60° (56.7° to 63.3° from the normal), every pixel reads, within
    // 5 σ of the plane (σ at most 2.2² · 0.08 / 66.5 = 5.8 mm).
    let plane = tilted_plane(&lens, 60.0);
    let seen = sensor_depth(&plane, &lens, BASELINE_M, &params, 1);
    assert_eq!(seen.count(DepthReading::Measured), 64 * 48);
    for (p, z) in seen.depth.pixels().zip(&plane) {
        let sigma = z * z * 0.08 / (lens.fx * BASELINE_M);
        assert!((f64::from(p.0[0]) - z).abs() < 5.0 * sigma);
    }
}

/// A 40×20 step: columns 0..20 at 1.8 m, 20..40 at 2.2 m (disparities
/// 36.95 and 30.23 px, a jump of 6.7 px).
fn step() -> (Intrinsics, Vec<f64>) {
    let lens = small_lens(40, 20);
    let z = (0..40 * 20)
        .map(|i| if i % 40 < 20 { 1.8 } else { 2.2 })
        .collect();
    (lens, z)
}

#[test]
fn a_depth_edge_leaves_a_hole_on_its_far_side() {
    let (lens, z) = step();
    let params = DepthSensorParams {
        mixed_pixel_share: 0.0,
        ..DepthSensorParams::default()
    };
    let sensor = sensor_depth(&z, &lens, BASELINE_M, &params, 3);
    for v in 0..20 {
        for u in 0..40 {
            let reading = sensor.readings[v * 40 + u];
            // Column 20 is the far side's first: its neighbours in column
            // 19 are nearer by 6.7 px of disparity.
            let expected = match u {
                20 => DepthReading::EdgeHole,
                _ => DepthReading::Measured,
            };
            assert_eq!(reading, expected, "pixel ({u}, {v})");
        }
    }
}

#[test]
fn a_silhouette_pixel_reads_a_depth_between_the_two_surfaces() {
    let (lens, z) = step();
    // Every near-side edge pixel mixed, no noise: the reading is the
    // disparity d_near + α (d_far − d_near), α in [0, 1), so its depth lies
    // in [1.8, 2.2) m: from the near surface up to, never at, the far one.
    let params = DepthSensorParams {
        mixed_pixel_share: 1.0,
        subpixel_px: 0.0,
        ..DepthSensorParams::default()
    };
    let sensor = sensor_depth(&z, &lens, BASELINE_M, &params, 3);
    let mixed: Vec<f64> = (0..20)
        .map(|v| {
            assert_eq!(sensor.readings[v * 40 + 19], DepthReading::Mixed);
            f64::from(sensor.depth.get_pixel(19, v as u32).0[0])
        })
        .collect();
    // (1.8 m as an f32 is 1.79999995 m.)
    assert!(
        mixed.iter().all(|&d| (1.8 - 1e-6..2.2).contains(&d)),
        "{mixed:?}"
    );
    // α is drawn per pixel: the 20 readings spread over the gap.
    let (lo, hi) = mixed
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &d| (l.min(d), h.max(d)));
    assert!(hi - lo > 0.15, "{lo} to {hi}");
    assert_eq!(sensor.count(DepthReading::Mixed), 20);
    // The rest read their own surface exactly (no noise), but column 20.
    assert_eq!(sensor.depth.get_pixel(5, 5).0[0], 1.8);
    assert_eq!(sensor.depth.get_pixel(30, 5).0[0], 2.2);
    // Against an open background there is nothing to mix with: a hole.
    let open: Vec<f64> = z
        .iter()
        .map(|&d| if d > 2.0 { f64::INFINITY } else { d })
        .collect();
    let open_params = DepthSensorParams {
        background_depth_m: None,
        ..params
    };
    let sensor = sensor_depth(&open, &lens, BASELINE_M, &open_params, 3);
    assert_eq!(sensor.readings[19], DepthReading::EdgeHole);
    assert_eq!(sensor.readings[30], DepthReading::NoSurface);
    assert_eq!(sensor.count(DepthReading::Mixed), 0);
}

#[test]
fn the_background_is_a_wall_at_its_depth_and_readings_out_of_range_are_none() {
    let lens = small_lens(8, 8);
    let nothing = vec![f64::INFINITY; 64];
    let params = DepthSensorParams {
        subpixel_px: 0.0,
        ..DepthSensorParams::default()
    };
    let wall = sensor_depth(&nothing, &lens, BASELINE_M, &params, 1);
    assert!(wall.depth.pixels().all(|p| p.0[0] == 3.5));
    let near = sensor_depth(&vec![0.2; 64], &lens, BASELINE_M, &params, 1);
    assert_eq!(near.count(DepthReading::OutOfRange), 64);
}

#[test]
fn the_images_are_the_same_with_sensor_depth_and_without() {
    let params = coarse_towel_params();
    let towel = GarmentSpec::with_defaults(Style::Towel);
    let scene = make_scene(&towel, HoldSpec::Node(NodeId(1)), &params, 7).unwrap();
    let without = RenderParams {
        depth: None,
        ..params.render
    };
    let plain = render_world(&scene.world, &scene.rig, &without, 7);
    for k in 0..2 {
        assert_eq!(scene.views[k].rgb, plain[k].rgb, "view {k}");
        let bits = |depth: &[f64]| depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&scene.views[k].depth_m), bits(&plain[k].depth_m));
        assert!(plain[k].sensor_depth.is_none());
        let sensor = scene.views[k].sensor_depth.as_ref().unwrap();
        // The towel is seen: readings within 1.5 to 3 m, and the wall.
        let on_cloth = (sensor.depth.pixels())
            .zip(&scene.views[k].depth_m)
            .filter(|(p, z)| z.is_finite() && p.0[0].is_finite())
            .count();
        assert!(on_cloth > 500, "{on_cloth}");
    }
    // The cell's observation carries the sensor depth of both views.
    let mut cell = Cell::hold(&towel, HoldSpec::Node(NodeId(1)), &params, 7).unwrap();
    let look = cell.observe().unwrap();
    for k in 0..2 {
        let depth = look.depth()[k].as_ref().unwrap();
        assert_eq!(depth.dimensions(), look.images()[k].dimensions());
        assert_eq!(look.images()[k].as_raw(), &scene.views[k].rgb);
        // The cell's first look is its scene's, holes (NaN) and all.
        let bits = |d: &drape_robot::DepthImage| d.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
        let scene_depth = &scene.views[k].sensor_depth.as_ref().unwrap().depth;
        assert_eq!(bits(depth), bits(scene_depth));
    }
}
