//! Depth maps on disk (`drape_io::depth`) and in scene folders: both layouts
//! round-trip, wrong sizes, types and units are refused in one line, a
//! scene folder of the old layout is a look without depth, and no mangled
//! file makes the reader panic.

use std::path::Path;

use drape_io::depth::{DepthFileError, read_depth, write_depth_png, write_depth_tiff};
use drape_robot::DepthImage;
use image::Luma;
use proptest::prelude::*;

mod common;

use common::temp_dir;

/// A 64×48 map: a ramp from 0.5 m to about 4.1 m in 0.1234567 m steps
/// across, no reading in the first row and at every seventh pixel.
fn ramp() -> DepthImage {
    DepthImage::from_fn(64, 48, |u, v| {
        let hole = v == 0 || (u + 64 * v) % 7 == 0;
        Luma([if hole {
            f32::NAN
        } else {
            0.5 + 0.1234567 * (u as f32 / 2.2) + 0.001 * v as f32
        }])
    })
}

fn same_holes(a: &DepthImage, b: &DepthImage) -> bool {
    a.pixels()
        .zip(b.pixels())
        .all(|(p, q)| p.0[0].is_nan() == q.0[0].is_nan())
}

#[test]
fn a_png_in_millimetres_round_trips_within_half_a_millimetre() {
    let dir = temp_dir("depth-png");
    let path = dir.path().join("depth_left.png");
    let depth = ramp();
    write_depth_png(&path, &depth).unwrap();
    let back = read_depth(&path, (64, 48)).unwrap();
    assert!(same_holes(&depth, &back));
    for (p, q) in depth.pixels().zip(back.pixels()) {
        if p.0[0].is_finite() {
            assert!(
                (p.0[0] - q.0[0]).abs() <= 0.0005 + 1e-6,
                "{} vs {}",
                p.0[0],
                q.0[0]
            );
        }
    }
    // As a driver writes it: 16-bit, millimetres, 0 for no reading.
    let raw = image::open(&path).unwrap().into_luma16();
    assert_eq!(raw.get_pixel(3, 0).0[0], 0);
    assert_eq!(raw.get_pixel(1, 1).0[0], 557); // 0.5 + 0.1234567 / 2.2 + 0.001 = 0.557 m
}

#[test]
fn a_float_tiff_in_metres_round_trips_exactly_and_reads_zero_as_no_reading() {
    let dir = temp_dir("depth-tiff");
    let path = dir.path().join("depth_left.tiff");
    let depth = ramp();
    write_depth_tiff(&path, &depth).unwrap();
    let back = read_depth(&path, (64, 48)).unwrap();
    assert!(same_holes(&depth, &back));
    for (p, q) in depth.pixels().zip(back.pixels()) {
        if p.0[0].is_finite() {
            assert_eq!(p.0[0].to_bits(), q.0[0].to_bits());
        }
    }
    // A driver's 0 for no reading is NaN too.
    let mut zeros = depth.clone();
    zeros.put_pixel(10, 10, Luma([0.0]));
    write_depth_tiff(&path, &zeros).unwrap();
    assert!(read_depth(&path, (64, 48)).unwrap().get_pixel(10, 10).0[0].is_nan());
}

#[test]
fn a_map_of_another_size_than_its_images_is_refused() {
    let dir = temp_dir("depth-size");
    let path = dir.path().join("d.png");
    write_depth_png(&path, &ramp()).unwrap();
    let e = read_depth(&path, (640, 480)).unwrap_err();
    assert!(matches!(e, DepthFileError::WrongSize { .. }));
    let line = e.to_string();
    assert!(line.contains("64×48") && line.contains("640×480"), "{line}");
    assert!(!line.contains('\n'));
}

#[test]
fn a_colour_image_or_an_8_bit_map_is_not_a_depth_map() {
    let dir = temp_dir("depth-type");
    let path = dir.path().join("d.png");
    image::RgbImage::new(64, 48).save(&path).unwrap();
    let e = read_depth(&path, (64, 48)).unwrap_err();
    assert!(matches!(e, DepthFileError::WrongType { .. }), "{e}");
    assert!(e.to_string().contains("an 8-bit RGB PNG"), "{e}");
    image::GrayImage::new(64, 48).save(&path).unwrap();
    let e = read_depth(&path, (64, 48)).unwrap_err();
    assert!(e.to_string().contains("an 8-bit greyscale PNG"), "{e}");
    let jpeg = dir.path().join("d.jpg");
    image::RgbImage::new(64, 48).save(&jpeg).unwrap();
    let e = read_depth(&jpeg, (64, 48)).unwrap_err();
    assert!(matches!(e, DepthFileError::WrongType { .. }), "{e}");
    std::fs::write(&path, b"not an image").unwrap();
    assert!(matches!(
        read_depth(&path, (64, 48)).unwrap_err(),
        DepthFileError::Decode { .. }
    ));
}

#[test]
fn millimetres_read_as_metres_and_metres_as_millimetres_are_refused_with_the_guess() {
    let dir = temp_dir("depth-units");
    // A float TIFF whose numbers are millimetres: 2000 "metres".
    let tiff = dir.path().join("d.tiff");
    let mm = DepthImage::from_pixel(64, 48, Luma([2000.0]));
    write_depth_tiff(&tiff, &mm).unwrap();
    let line = read_depth(&tiff, (64, 48)).unwrap_err().to_string();
    assert!(line.contains("millimetres read as metres?"), "{line}");
    assert!(
        line.contains("100 %") && line.contains("median 2000 m"),
        "{line}"
    );
    // A 16-bit PNG whose numbers are metres (2): 2 "millimetres".
    let png = dir.path().join("d.png");
    image::ImageBuffer::<Luma<u16>, Vec<u16>>::from_pixel(64, 48, Luma([2]))
        .save(&png)
        .unwrap();
    let line = read_depth(&png, (64, 48)).unwrap_err().to_string();
    assert!(line.contains("metres written as millimetres?"), "{line}");
    // A few readings out of range are kept: a camera may see 12 m.
    let mut some_far = ramp();
    some_far.put_pixel(5, 5, Luma([12.0]));
    write_depth_tiff(&tiff, &some_far).unwrap();
    assert_eq!(
        read_depth(&tiff, (64, 48)).unwrap().get_pixel(5, 5).0[0],
        12.0
    );
}

#[test]
fn a_scene_folder_of_the_old_layout_is_a_look_without_depth() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/scene_pullover_node10");
    let dir = temp_dir("depth-old-layout");
    for file in ["left.png", "right.png", "rig.json", "grip.json"] {
        std::fs::copy(data.join(file), dir.path().join(file)).unwrap();
    }
    // No depth at all: a look without depth.
    let look = drape_io::look::read_look(dir.path()).unwrap();
    assert!(look.depth().iter().all(Option::is_none));
    // A camera's depth map beside the images is read.
    let (w, h) = look.images()[0].dimensions();
    let plane = DepthImage::from_pixel(w, h, Luma([2.0]));
    let left = dir.path().join("depth_left.png");
    write_depth_png(&left, &plane).unwrap();
    let look = drape_io::look::read_look(dir.path()).unwrap();
    let read = look.depth()[0].as_ref().unwrap();
    assert!(read.iter().all(|z| (z - 2.0).abs() < 1e-6));
    assert!(look.depth()[1].is_none());
    // drape before the sensor depth wrote the truth as depth_*.png beside
    // mask_*.png: that is no camera's, and the look has no depth.
    image::GrayImage::new(w, h)
        .save(dir.path().join("mask_left.png"))
        .unwrap();
    assert!(drape_io::look::is_old_layout(dir.path()));
    let look = drape_io::look::read_look(dir.path()).unwrap();
    assert!(look.depth().iter().all(Option::is_none));
    // A wrong depth map in a scene folder is refused, naming it.
    std::fs::remove_file(dir.path().join("mask_left.png")).unwrap();
    let small = DepthImage::from_pixel(10, 10, Luma([2.0]));
    write_depth_png(&left, &small).unwrap();
    let Err(e) = drape_io::look::read_look(dir.path()) else {
        panic!("a 10×10 depth map was read")
    };
    assert!(e.to_string().contains("depth_left.png"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn mangled_depth_files_give_an_error_or_a_map(
        tiff in any::<bool>(),
        at in 0usize..4000,
        bytes in proptest::collection::vec(any::<u8>(), 1..16),
        cut in any::<bool>(),
    ) {
        let dir = temp_dir("depth-fuzz");
        let path = dir.path().join("d");
        match tiff {
            true => write_depth_tiff(&path, &ramp()).unwrap(),
            false => write_depth_png(&path, &ramp()).unwrap(),
        }
        let mut data = std::fs::read(&path).unwrap();
        let at = at % data.len();
        match cut {
            true => data.truncate(at),
            false => {
                let end = (at + bytes.len()).min(data.len());
                data.splice(at..end, bytes);
            }
        }
        std::fs::write(&path, &data).unwrap();
        let _ = read_depth(&path, (64, 48));
    }
}
