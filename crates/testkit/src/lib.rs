//! The fixtures that the verdict's and the controller's tests share: a stereo
//! rig before a garment held from above, the first gripper's pose there, and
//! a stereo pair painted from a shape's silhouettes. A dev-dependency only.

use drape_camera::{Camera, StereoRig, StereoRigSpec};
use drape_geom::{Matrix3, Point3, Pose, Rotation, Vector3};
use drape_imaging::Mask;
use image::{Rgb, RgbImage};

/// The cloth's colour in a painted look.
pub const CLOTH: Rgb<u8> = Rgb([40, 60, 170]);
/// The background's.
pub const BACKGROUND: Rgb<u8> = Rgb([128, 128, 128]);

/// The default rig 1.6 m in front of the garment (along −Y), looking at
/// (0, 0, 1) m, Z up.
pub fn rig() -> StereoRig {
    StereoRig::looking_at(
        &StereoRigSpec::default(),
        &Point3::new(0.0, -1.6, 1.0),
        &Point3::new(0.0, 0.0, 1.0),
        &Vector3::z(),
    )
    .expect("the default rig looks at a point in front of it")
}

/// The first gripper above the scene, at (−0.2, 0, 1.5) m: fingers (+Z)
/// down, jaws (+Y) closing towards the cameras.
pub fn first_grip() -> Pose {
    let (x, y, z) = (Vector3::x(), -Vector3::y(), -Vector3::z());
    let rotation = Rotation::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[x, y, z]),
    ));
    Pose::from_parts(Point3::new(-0.2, 0.0, 1.5).coords.into(), rotation)
}

/// What `rig`'s cameras see of a shape whose silhouette in a camera is
/// `silhouette(camera)`: the cloth blue on a grey background, left first.
pub fn painted_pair(rig: &StereoRig, silhouette: impl Fn(&Camera) -> Mask) -> [RgbImage; 2] {
    [rig.left(), rig.right()].map(|camera| {
        let (w, h) = camera.image_size();
        let mask = silhouette(camera);
        RgbImage::from_fn(w, h, |u, v| match mask.get(u as usize, v as usize) {
            true => CLOTH,
            false => BACKGROUND,
        })
    })
}
