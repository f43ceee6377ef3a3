//! Depth maps on disk, as depth camera drivers write them, read into a
//! [`DepthImage`] (metres along the optical axis, NaN where the sensor
//! measured nothing; the conventions of `drape_robot::DepthImage`).
//!
//! Two layouts are read, recognised by the file's bytes, not its name:
//!
//! - a 16-bit greyscale PNG (or TIFF) in **millimetres**, 0 for no reading:
//!   what RealSense's tools and ROS's `16UC1` depth topics save;
//! - a 32-bit float greyscale TIFF in **metres**, NaN or 0 for no reading:
//!   the ZED files of the ICRA 2024 cloth competition.
//!
//! A depth map must be its camera's image size, and its readings must
//! mostly lie where a depth camera before a hanging garment reads
//! ([`PLAUSIBLE_DEPTH_M`]); a map whose readings mostly lie elsewhere is
//! refused with a guess at the slip (millimetres read as metres, say).
//! Readings that are negative or infinite count against that, and are then
//! taken as none. drape writes the PNG layout ([`write_depth_png`]) and,
//! for tests and other tools, the TIFF one ([`write_depth_tiff`]).

use std::io::{BufReader, BufWriter};
use std::path::Path;

use drape_robot::DepthImage;
use image::{DynamicImage, ImageFormat, ImageReader, Luma};

/// The depths a depth camera before a hanging garment reads, metres: a
/// map whose valid readings mostly lie outside is refused.
pub const PLAUSIBLE_DEPTH_M: std::ops::RangeInclusive<f64> = 0.1..=10.0;

/// A depth map that cannot be read, or is not what its camera gives.
#[derive(Debug, thiserror::Error)]
pub enum DepthFileError {
    /// The file cannot be opened.
    #[error("cannot read depth map {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a readable image.
    #[error("{path}: not a readable PNG or TIFF depth map: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// The decoder's message.
        reason: String,
    },
    /// The image holds something else than depth.
    #[error(
        "{path}: a depth map is a 16-bit greyscale PNG in millimetres or a 32-bit float greyscale TIFF in metres, not {found}"
    )]
    WrongType {
        /// The file.
        path: String,
        /// What it holds (`an 8-bit RGB PNG`).
        found: String,
    },
    /// The map is not its camera's image size.
    #[error(
        "{path}: the depth map is {found_w}×{found_h} pixels, but its camera's images are {w}×{h}"
    )]
    WrongSize {
        /// The file.
        path: String,
        /// The map's width.
        found_w: u32,
        /// The map's height.
        found_h: u32,
        /// The images' width.
        w: u32,
        /// The images' height.
        h: u32,
    },
    /// The readings mostly lie outside [`PLAUSIBLE_DEPTH_M`].
    #[error(
        "{path}: {percent:.0} % of its readings lie outside 0.1–10 m (median {median_m} m): {guess}"
    )]
    Implausible {
        /// The file.
        path: String,
        /// The share of the readings outside, percent.
        percent: f64,
        /// The median reading as read, metres.
        median_m: f64,
        /// What the slip probably was.
        guess: &'static str,
    },
    /// The file cannot be written.
    #[error("cannot write depth map {path}: {reason}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        reason: String,
    },
}

/// Reads a depth map (either layout of the module docs) of a camera whose
/// images are `image_size` (width, height) pixels.
pub fn read_depth(
    path: impl AsRef<Path>,
    image_size: (u32, u32),
) -> Result<DepthImage, DepthFileError> {
    let path = path.as_ref();
    let depth = decode_depth(path)?;
    let (w, h) = image_size;
    if depth.dimensions() != (w, h) {
        return Err(DepthFileError::WrongSize {
            path: path.display().to_string(),
            found_w: depth.width(),
            found_h: depth.height(),
            w,
            h,
        });
    }
    check_plausible(&path.display().to_string(), depth)
}

/// The map as stored, in metres (NaN for no reading), of any size.
fn decode_depth(path: &Path) -> Result<DepthImage, DepthFileError> {
    let decode = |reason: String| DepthFileError::Decode {
        path: path.display().to_string(),
        reason,
    };
    let io = |source| DepthFileError::Io {
        path: path.display().to_string(),
        source,
    };
    let reader = ImageReader::open(path)
        .map_err(io)?
        .with_guessed_format()
        .map_err(|e| decode(e.to_string()))?;
    let wrong = |found: String| DepthFileError::WrongType {
        path: path.display().to_string(),
        found,
    };
    match reader.format() {
        Some(ImageFormat::Png) => match reader.decode().map_err(|e| decode(e.to_string()))? {
            DynamicImage::ImageLuma16(mm) => Ok(from_millimetres(&mm)),
            other => Err(wrong(format!("{} PNG", describe(&other)))),
        },
        Some(ImageFormat::Tiff) => decode_tiff(path),
        Some(format) => Err(wrong(format!("a {format:?} image"))),
        None => Err(decode("unrecognised image format".into())),
    }
}

/// A TIFF depth map: float metres or 16-bit millimetres, one channel.
/// (The `image` crate decodes no float greyscale TIFF, so the `tiff`
/// crate it uses reads it.)
fn decode_tiff(path: &Path) -> Result<DepthImage, DepthFileError> {
    let decode = |e: tiff::TiffError| DepthFileError::Decode {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let wrong = |found: String| DepthFileError::WrongType {
        path: path.display().to_string(),
        found,
    };
    let file = std::fs::File::open(path).map_err(|source| DepthFileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let mut decoder = tiff::decoder::Decoder::new(BufReader::new(file)).map_err(decode)?;
    let (w, h) = decoder.dimensions().map_err(decode)?;
    let colour = decoder.colortype().map_err(decode)?;
    if !matches!(colour, tiff::ColorType::Gray(_)) {
        return Err(wrong(format!("a {colour:?} TIFF")));
    }
    let samples = w as usize * h as usize;
    let image = match decoder.read_image().map_err(decode)? {
        tiff::decoder::DecodingResult::F32(metres) if metres.len() == samples => {
            DepthImage::from_raw(
                w,
                h,
                metres
                    .iter()
                    .map(|&z| if z == 0.0 { f32::NAN } else { z })
                    .collect(),
            )
        }
        tiff::decoder::DecodingResult::U16(mm) if mm.len() == samples => {
            image::ImageBuffer::<Luma<u16>, Vec<u16>>::from_raw(w, h, mm)
                .map(|mm| from_millimetres(&mm))
        }
        other => return Err(wrong(format!("a TIFF of {}", sample_kind(&other)))),
    };
    image.ok_or_else(|| wrong("a TIFF of another size than it says".into()))
}

fn sample_kind(result: &tiff::decoder::DecodingResult) -> &'static str {
    use tiff::decoder::DecodingResult::*;
    match result {
        U8(_) => "8-bit integers",
        U16(_) => "16-bit integers",
        U32(_) => "32-bit integers",
        U64(_) => "64-bit integers",
        F16(_) => "16-bit floats",
        F32(_) => "32-bit floats",
        F64(_) => "64-bit floats",
        I8(_) => "8-bit signed integers",
        I16(_) => "16-bit signed integers",
        I32(_) => "32-bit signed integers",
        I64(_) => "64-bit signed integers",
    }
}

/// `an 8-bit RGB`, for the message of a PNG that is no depth map.
fn describe(image: &DynamicImage) -> &'static str {
    match image {
        DynamicImage::ImageLuma8(_) => "an 8-bit greyscale",
        DynamicImage::ImageLumaA8(_) => "an 8-bit greyscale-and-alpha",
        DynamicImage::ImageRgb8(_) => "an 8-bit RGB",
        DynamicImage::ImageRgba8(_) => "an 8-bit RGBA",
        DynamicImage::ImageLumaA16(_) => "a 16-bit greyscale-and-alpha",
        DynamicImage::ImageRgb16(_) => "a 16-bit RGB",
        DynamicImage::ImageRgba16(_) => "a 16-bit RGBA",
        _ => "a colour",
    }
}

fn from_millimetres(mm: &image::ImageBuffer<Luma<u16>, Vec<u16>>) -> DepthImage {
    DepthImage::from_fn(mm.width(), mm.height(), |u, v| {
        let d = mm.get_pixel(u, v).0[0];
        Luma([if d == 0 {
            f32::NAN
        } else {
            f32::from(d) * 1e-3
        }])
    })
}

/// Checks a depth map already in metres (from a driver's array rather than a
/// file; `name`, what it is, names it in the error where a file's path
/// would be) as [`read_depth`] checks a file's: readings mostly in
/// [`PLAUSIBLE_DEPTH_M`], and anything not a positive finite number made
/// NaN.
pub fn check_depth(name: &str, depth: DepthImage) -> Result<DepthImage, DepthFileError> {
    check_plausible(name, depth)
}

/// The map, when its readings mostly lie in [`PLAUSIBLE_DEPTH_M`]; its
/// negative and infinite readings then taken as none. `name` names it in
/// the error.
fn check_plausible(name: &str, mut depth: DepthImage) -> Result<DepthImage, DepthFileError> {
    let mut readings: Vec<f64> = (depth.pixels())
        .map(|p| f64::from(p.0[0]))
        .filter(|z| !z.is_nan())
        .collect();
    let outside = readings
        .iter()
        .filter(|&&z| !PLAUSIBLE_DEPTH_M.contains(&z))
        .count();
    // A map with no readings at all is a sensor that saw nothing in range.
    if 2 * outside > readings.len() {
        readings.sort_by(f64::total_cmp);
        let median_m = readings[readings.len() / 2];
        let guess = if median_m > 10.0 && PLAUSIBLE_DEPTH_M.contains(&(median_m * 1e-3)) {
            "millimetres read as metres? A float TIFF holds metres"
        } else if median_m < 0.1 && PLAUSIBLE_DEPTH_M.contains(&(median_m * 1e3)) {
            "metres written as millimetres? A 16-bit PNG holds millimetres"
        } else {
            "not a depth map in metres or millimetres (a disparity map?)"
        };
        return Err(DepthFileError::Implausible {
            path: name.into(),
            percent: 100.0 * outside as f64 / readings.len() as f64,
            median_m: (median_m * 1e3).round() / 1e3,
            guess,
        });
    }
    for p in depth.pixels_mut() {
        if !(p.0[0].is_finite() && p.0[0] > 0.0) {
            p.0[0] = f32::NAN;
        }
    }
    Ok(depth)
}

/// Writes a depth map as a 16-bit greyscale PNG in millimetres (rounded,
/// 1 to 65535), 0 where there is no reading (NaN, or not above 0).
pub fn write_depth_png(path: impl AsRef<Path>, depth: &DepthImage) -> Result<(), DepthFileError> {
    let path = path.as_ref();
    let mm = image::ImageBuffer::<Luma<u16>, Vec<u16>>::from_fn(
        depth.width(),
        depth.height(),
        |u, v| {
            let z = f64::from(depth.get_pixel(u, v).0[0]);
            Luma([if z.is_finite() && z > 0.0 {
                (z * 1000.0).round().clamp(1.0, 65535.0) as u16
            } else {
                0
            }])
        },
    );
    mm.save_with_format(path, ImageFormat::Png)
        .map_err(|e| DepthFileError::Write {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
}

/// Writes a depth map as a 32-bit float greyscale TIFF in metres, NaN
/// where there is no reading, deflated (a map is mostly smooth).
pub fn write_depth_tiff(path: impl AsRef<Path>, depth: &DepthImage) -> Result<(), DepthFileError> {
    let path = path.as_ref();
    let fail = |reason: String| DepthFileError::Write {
        path: path.display().to_string(),
        reason,
    };
    let file = std::fs::File::create(path).map_err(|e| fail(e.to_string()))?;
    let mut encoder = tiff::encoder::TiffEncoder::new(BufWriter::new(file))
        .map_err(|e| fail(e.to_string()))?
        .with_compression(tiff::encoder::Compression::Deflate(
            tiff::encoder::compression::DeflateLevel::default(),
        ));
    encoder
        .write_image::<tiff::encoder::colortype::Gray32Float>(
            depth.width(),
            depth.height(),
            depth.as_raw(),
        )
        .map_err(|e| fail(e.to_string()))
}
