//! Images and masks on disk: colour images (PNG or JPEG, recognised by
//! content) in, PNG out, and garment masks.
//!
//! A mask file is any image the colour reader accepts; a pixel belongs to
//! the garment when any of its colour channels is non-zero (a black
//! background, whatever the foreground colour). An alpha channel, if there
//! is one, is ignored: masks painted in image editors often carry a fully
//! opaque alpha.
//!
//! Colour images are converted to 8-bit RGB whatever they were stored as
//! (grey, RGBA, 16-bit), because the observed region is found in RGB.

use std::path::Path;

use drape_imaging::Mask;
use image::{DynamicImage, ImageReader, RgbImage};

/// An image file that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ImageFileError {
    /// The file cannot be opened.
    #[error("cannot read image {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a PNG or JPEG image, or it is truncated.
    #[error("{path}: not a readable PNG or JPEG image: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// The decoder's message.
        reason: String,
    },
    /// The file cannot be written.
    #[error("cannot write image {path}: {reason}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        reason: String,
    },
}

/// Reads a colour image (PNG or JPEG, recognised by its bytes, not its
/// name) as 8-bit RGB.
pub fn read_rgb_image(path: impl AsRef<Path>) -> Result<RgbImage, ImageFileError> {
    Ok(read_image(path.as_ref())?.to_rgb8())
}

/// Reads an image (PNG or JPEG, recognised by its bytes) as stored.
fn read_image(path: &Path) -> Result<DynamicImage, ImageFileError> {
    let decode = |reason: String| ImageFileError::Decode {
        path: path.display().to_string(),
        reason,
    };
    let reader = ImageReader::open(path)
        .map_err(|source| ImageFileError::Io {
            path: path.display().to_string(),
            source,
        })?
        .with_guessed_format()
        .map_err(|e| decode(e.to_string()))?;
    if reader.format().is_none() {
        return Err(decode("unrecognised image format".into()));
    }
    reader.decode().map_err(|e| decode(e.to_string()))
}

/// Reads a mask: a pixel is set when any colour channel is non-zero, at
/// the file's own bit depth (a 16-bit label image's garment at 1 would be 0
/// in 8 bits).
pub fn read_mask(path: impl AsRef<Path>) -> Result<Mask, ImageFileError> {
    Ok(mask_from_image(&read_image(path.as_ref())?.to_rgb16()))
}

/// The mask of an image's non-black pixels, at its own bit depth.
pub fn mask_from_image<P>(image: &image::ImageBuffer<image::Rgb<P>, Vec<P>>) -> Mask
where
    P: image::Primitive,
    image::Rgb<P>: image::Pixel<Subpixel = P>,
{
    Mask::from_fn(image.width() as usize, image.height() as usize, |u, v| {
        image.get_pixel(u as u32, v as u32).0 != [P::DEFAULT_MIN_VALUE; 3]
    })
}

/// A mask as a black-and-white image (set pixels white).
pub fn image_from_mask(mask: &Mask) -> RgbImage {
    RgbImage::from_fn(mask.width() as u32, mask.height() as u32, |u, v| {
        let on = mask.get(u as usize, v as usize);
        image::Rgb(if on { [255; 3] } else { [0; 3] })
    })
}

/// Writes an RGB image as PNG, creating the parent folder.
pub fn write_png(path: impl AsRef<Path>, image: &RgbImage) -> Result<(), ImageFileError> {
    let path = path.as_ref();
    let fail = |reason: String| ImageFileError::Write {
        path: path.display().to_string(),
        reason,
    };
    if let Some(parent) = path.parent() {
        crate::file_error::create_folder(parent).map_err(|e| fail(e.to_string()))?;
    }
    image
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| fail(e.to_string()))
}
