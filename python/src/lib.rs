//! `drape._drape`, the extension module of the `drape` Python package: the
//! library crates (not the CLI) behind Python types. The pure-Python
//! package (`python/drape/__init__.py`) re-exports it and turns the JSON
//! values of estimates, grasp plans and verdicts into attribute records.
//!
//! Conventions kept here: arrays in, arrays out, checked for shape and dtype
//! with a `ValueError` naming the argument; poses are 4×4 float arrays in
//! metres, checked for rigidity; every library error is a `DrapeError`
//! carrying the one line the CLI prints; the GIL is released during every
//! call that computes (estimate, predict, grasp, the cell's steps).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use drape_camera::StereoRig;
use drape_estimate::{EstimateParams, Estimator, Observation, PointKind, Procedure, StateEstimate};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Sizes, Style};
use drape_geom::{Matrix3, Point3, Pose, Real, Rotation, Vector3};
use drape_grasp::{GraspParams, GraspPlan};
use drape_imaging::Mask;
use drape_io::cloth_competition::Arm;
use drape_predict::cloth_model::CLOTH_MODEL_EDGE_M;
use drape_predict::{PredictionModel, PredictionSet, Predictor};
use drape_robot::{DepthImage, Hand, Robot};
use image::RgbImage;
use numpy::ndarray::{Array2, Array3};
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyModule;

create_exception!(
    _drape,
    DrapeError,
    PyException,
    "A library error (bad input files, an estimate or a grasp that cannot be made, the cell refusing an action), carrying the one-line message the drape CLI prints."
);

/// An error and its causes on one line, outermost first, leaving out a
/// cause the message before it already ends with (the CLI's rule).
fn error_line(error: &(dyn std::error::Error + 'static)) -> String {
    let mut line = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !line.ends_with(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        source = cause.source();
    }
    line
}

/// A library error as a `DrapeError`, `stage` first as the CLI says it.
fn drape_err(stage: &str, error: impl std::error::Error + 'static) -> PyErr {
    DrapeError::new_err(format!("{stage}: {}", error_line(&error)))
}

fn value_err(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// A camera's intrinsic matrix K.
fn camera_matrix(k: &drape_camera::Intrinsics) -> Array2<f64> {
    numpy::ndarray::arr2(&[[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])
}

// ---------------------------------------------------------------------------
// Arrays in and out.

/// The array `obj` as a NumPy array, or a ValueError naming `what`.
fn untyped<'a, 'py>(
    obj: &'a Bound<'py, PyAny>,
    what: &str,
    expected: &str,
) -> PyResult<&'a Bound<'py, PyUntypedArray>> {
    obj.cast::<PyUntypedArray>().map_err(|_| {
        let kind = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        value_err(format!(
            "{what}: expected a NumPy array ({expected}), got {kind}"
        ))
    })
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
    format!("({})", parts.join(", "))
}

/// An H×W×3 uint8 image (RGB, or BGR when `bgr`).
fn rgb_image(obj: &Bound<'_, PyAny>, what: &str, bgr: bool) -> PyResult<RgbImage> {
    let expected = "H×W×3 uint8";
    let array = untyped(obj, what, expected)?;
    let shape = array.shape().to_vec();
    let dtype = array.dtype().to_string();
    if shape.len() != 3 || shape[2] != 3 {
        return Err(value_err(format!(
            "{what}: expected an {expected} image, got shape {}",
            shape_text(&shape)
        )));
    }
    let typed = array.cast::<PyArray3<u8>>().map_err(|_| {
        value_err(format!(
            "{what}: expected an {expected} image, got dtype {dtype} (convert with .astype(numpy.uint8) if it holds 0-255)"
        ))
    })?;
    let (h, w) = (shape[0], shape[1]);
    if h == 0 || w == 0 {
        return Err(value_err(format!("{what}: the image is empty")));
    }
    let readonly = typed.readonly();
    let mut bytes = match readonly.as_slice() {
        Ok(slice) => slice.to_vec(),
        // A view (a crop, a channel flip): copied element by element.
        Err(_) => readonly.as_array().iter().copied().collect(),
    };
    if bgr {
        for pixel in bytes.chunks_exact_mut(3) {
            pixel.swap(0, 2);
        }
    }
    RgbImage::from_raw(w as u32, h as u32, bytes)
        .ok_or_else(|| value_err(format!("{what}: cannot take a {w}×{h} image")))
}

/// An H×W float32 depth map in metres, the size of its image.
/// Reads an array argument named `what` as an image of `size`.
type ArrayReader<T> = fn(&Bound<'_, PyAny>, &str, (u32, u32)) -> PyResult<T>;

/// Each view's optional array (`{what}_left`, `{what}_right`), read by
/// `read` at its view's image size.
fn per_view<T>(
    arrays: [Option<&Bound<'_, PyAny>>; 2],
    what: &str,
    sizes: [(u32, u32); 2],
    read: ArrayReader<T>,
) -> PyResult<[Option<T>; 2]> {
    let [left, right] = [
        (arrays[0], "left", sizes[0]),
        (arrays[1], "right", sizes[1]),
    ]
    .map(|(array, side, size)| {
        array
            .map(|a| read(a, &format!("{what}_{side}"), size))
            .transpose()
    });
    Ok([left?, right?])
}

fn depth_image(obj: &Bound<'_, PyAny>, what: &str, size: (u32, u32)) -> PyResult<DepthImage> {
    let expected = "H×W float32, metres";
    let array = untyped(obj, what, expected)?;
    let shape = array.shape().to_vec();
    let dtype = array.dtype().to_string();
    let (w, h) = size;
    if shape != [h as usize, w as usize] {
        return Err(value_err(format!(
            "{what}: expected a depth map of its image's shape ({h}, {w}), {expected}; got shape {}",
            shape_text(&shape)
        )));
    }
    let typed = array.cast::<PyArray2<f32>>().map_err(|_| {
        value_err(format!(
            "{what}: expected a depth map as float32 metres, got dtype {dtype} (a uint16 map in millimetres: depth.astype(numpy.float32) / 1000)"
        ))
    })?;
    let values: Vec<f32> = typed.readonly().as_array().iter().copied().collect();
    let depth = DepthImage::from_raw(w, h, values)
        .ok_or_else(|| value_err(format!("{what}: cannot take the depth map")))?;
    drape_io::depth::check_depth(what, depth).map_err(|e| value_err(e.to_string()))
}

/// An H×W mask (bool or any integer; non-zero is the garment).
fn mask(obj: &Bound<'_, PyAny>, what: &str, size: (u32, u32)) -> PyResult<Mask> {
    let expected = "H×W bool or uint8, non-zero = garment";
    let array = untyped(obj, what, expected)?;
    let shape = array.shape().to_vec();
    let (w, h) = size;
    if shape != [h as usize, w as usize] {
        return Err(value_err(format!(
            "{what}: expected a mask of its image's shape ({h}, {w}), got shape {}",
            shape_text(&shape)
        )));
    }
    let data: Vec<bool> = if let Ok(typed) = array.cast::<PyArray2<bool>>() {
        typed.readonly().as_array().iter().copied().collect()
    } else if let Ok(typed) = array.cast::<PyArray2<u8>>() {
        typed
            .readonly()
            .as_array()
            .iter()
            .map(|&v| v != 0)
            .collect()
    } else {
        return Err(value_err(format!(
            "{what}: expected a mask ({expected}), got dtype {}",
            array.dtype()
        )));
    };
    Mask::from_vec(w as usize, h as usize, data)
        .ok_or_else(|| value_err(format!("{what}: cannot take the mask")))
}

/// How far a pose's rotation may be from orthonormal.
const RIGID_TOLERANCE: Real = 1e-6;
/// A translation this far from the world's origin is taken for millimetres.
const FARTHEST_M: Real = 100.0;

/// A 4×4 rigid transform in metres (any real dtype).
fn pose(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Pose> {
    let np = obj.py().import("numpy")?;
    let converted = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| value_err(format!("{what}: expected a 4×4 pose array of numbers")))?;
    let array = converted
        .cast::<PyArray2<f64>>()
        .map_err(|_| value_err(format!("{what}: expected a 4×4 pose array")))?;
    let shape = array.shape().to_vec();
    if shape != [4, 4] {
        return Err(value_err(format!(
            "{what}: expected a 4×4 pose array, got shape {}",
            shape_text(&shape)
        )));
    }
    let m = array.readonly().as_array().to_owned();
    pose_from_matrix(&m).map_err(|reason| value_err(format!("{what}: {reason}")))
}

/// The pose of a 4×4 matrix, or why it is not a rigid transform in metres.
fn pose_from_matrix(m: &Array2<f64>) -> Result<Pose, String> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err("the pose holds a NaN or an infinity".into());
    }
    let last = [m[[3, 0]], m[[3, 1]], m[[3, 2]], m[[3, 3]]];
    if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-9 {
        return Err(format!(
            "not a rigid transform: the last row is {last:?}, not [0, 0, 0, 1]"
        ));
    }
    let r = Matrix3::from_fn(|i, j| m[[i, j]]);
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if off > RIGID_TOLERANCE {
        return Err(format!(
            "not a rigid transform: its rotation is not orthonormal (RᵀR is {off:.1e} off the identity; scaled or sheared?)"
        ));
    }
    if r.determinant() < 0.0 {
        return Err("not a rigid transform: its rotation is a reflection (determinant −1)".into());
    }
    let t = Vector3::new(m[[0, 3]], m[[1, 3]], m[[2, 3]]);
    if t.norm() > FARTHEST_M {
        return Err(format!(
            "its translation is {:.1} m from the origin: poses are in metres (millimetres given?)",
            t.norm()
        ));
    }
    // The nearest rotation, so that a matrix rounded in a file stays one.
    let rotation = Rotation::from_matrix_eps(&r, 1e-12, 100, Rotation::identity());
    Ok(Pose::from_parts(t.into(), rotation))
}

fn matrix_of(pose: &Pose) -> Array2<f64> {
    let m = pose.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(i, j)| m[(i, j)])
}

fn pose_array<'py>(py: Python<'py>, pose: &Pose) -> Bound<'py, PyArray2<f64>> {
    matrix_of(pose).into_pyarray(py)
}

fn image_array<'py>(py: Python<'py>, image: &RgbImage) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let (w, h) = image.dimensions();
    let array = Array3::from_shape_vec((h as usize, w as usize, 3), image.as_raw().clone())
        .map_err(|e| DrapeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

fn depth_array<'py>(py: Python<'py>, depth: &DepthImage) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (w, h) = depth.dimensions();
    let array = Array2::from_shape_vec((h as usize, w as usize), depth.as_raw().clone())
        .map_err(|e| DrapeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// A JSON value as the Python value `json.loads` makes of it.
fn py_json<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| DrapeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

fn hand(name: &str) -> PyResult<Hand> {
    match name {
        "first" => Ok(Hand::First),
        "second" => Ok(Hand::Second),
        other => Err(value_err(format!(
            "hand {other:?}: give \"first\" or \"second\""
        ))),
    }
}

// ---------------------------------------------------------------------------
// Garments.

/// A garment: its style, sizes (metres) and material, as a garment file
/// (`drape.garment/1`) holds it.
#[pyclass(module = "drape._drape", frozen)]
#[derive(Clone)]
pub struct Garment {
    spec: GarmentSpec,
}

#[pymethods]
impl Garment {
    /// A garment of `style` (pullover, tshirt, trousers, towel); sizes not
    /// given take an adult's defaults; `material` a preset name.
    #[new]
    #[pyo3(signature = (style, sizes = None, material = "stiff"))]
    fn new(style: &str, sizes: Option<HashMap<String, f64>>, material: &str) -> PyResult<Garment> {
        let style: Style = style.parse().map_err(|e| value_err(format!("{e}")))?;
        let mut given: Vec<(String, f64)> = sizes.unwrap_or_default().into_iter().collect();
        given.sort_by(|a, b| a.0.cmp(&b.0));
        let sizes = Sizes::new(style, &given).map_err(|e| value_err(e.to_string()))?;
        let material = Material::preset(material).map_err(|e| value_err(e.to_string()))?;
        let spec = GarmentSpec {
            style,
            sizes,
            material,
        };
        GarmentModel::build(&spec).map_err(|e| value_err(format!("garment: {e}")))?;
        Ok(Garment { spec })
    }

    /// Reads a garment file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Garment> {
        let spec = drape_io::garment::read_garment(&path).map_err(|e| drape_err("garment", e))?;
        Ok(Garment { spec })
    }

    /// Writes the garment file.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        drape_io::garment::write_garment(&path, &self.spec).map_err(|e| drape_err("garment", e))
    }

    /// The garment file's JSON text.
    fn to_json(&self) -> String {
        serde_json::to_string_pretty(&drape_io::garment::garment_to_value(&self.spec))
            .unwrap_or_default()
    }

    /// The style's name.
    #[getter]
    fn style(&self) -> &'static str {
        self.spec.style.name()
    }

    /// Every size, metres.
    #[getter]
    fn sizes(&self) -> HashMap<String, f64> {
        self.spec
            .sizes
            .iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect()
    }

    /// The sizes as a tape measure reads them: each off by up to
    /// `error` (a fraction, 0.03 for ±3 %), drawn from `seed`; what the
    /// simulated cell tells the vision module.
    #[pyo3(signature = (error = 0.03, seed = 0))]
    fn measured(&self, error: f64, seed: u64) -> PyResult<Garment> {
        let spec = self
            .spec
            .perturbed(error, seed)
            .map_err(|e| value_err(format!("measured: {e}")))?;
        Ok(Garment { spec })
    }

    fn __repr__(&self) -> String {
        let sizes: Vec<String> = self
            .spec
            .sizes
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        format!("Garment({}, {})", self.spec.style.name(), sizes.join(", "))
    }

    fn __eq__(&self, other: &Garment) -> bool {
        self.spec == other.spec
    }
}

// ---------------------------------------------------------------------------
// Prediction sets.

/// A prediction set (every hold's hanging shapes) of a garment, with the
/// garment model and the estimators made of it (one per procedure, kept so
/// that each estimate reuses its scratch).
#[pyclass(module = "drape._drape", frozen)]
pub struct Prediction {
    set: Arc<PredictionSet>,
    model: Arc<GarmentModel>,
    source: String,
    estimators: Mutex<HashMap<&'static str, Estimator>>,
}

impl Prediction {
    fn new(set: PredictionSet, source: String) -> PyResult<Prediction> {
        let model = GarmentModel::build(&set.garment).map_err(|e| drape_err("prediction", e))?;
        Ok(Prediction {
            set: Arc::new(set),
            model: Arc::new(model),
            source,
            estimators: Mutex::new(HashMap::new()),
        })
    }

    /// Runs `f` with this set's estimator of `procedure`, made on first use.
    fn with_estimator<T>(
        &self,
        procedure: &'static str,
        f: impl FnOnce(&mut Estimator) -> T,
    ) -> Result<T, drape_estimate::EstimateError> {
        let mut estimators = self.estimators.lock().unwrap_or_else(|p| p.into_inner());
        if !estimators.contains_key(procedure) {
            let params = EstimateParams {
                procedure: match procedure {
                    "paper" => Procedure::Paper,
                    _ => Procedure::Extended,
                },
                ..EstimateParams::default()
            };
            let estimator = Estimator::new((*self.set).clone(), (*self.model).clone(), params)?;
            estimators.insert(procedure, estimator);
        }
        let estimator = estimators
            .get_mut(procedure)
            .expect("the estimator was just made");
        Ok(f(estimator))
    }
}

#[pymethods]
impl Prediction {
    /// Reads a prediction file (`drape.prediction/1`).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Prediction> {
        let set = py
            .detach(|| drape_io::prediction::read_prediction(&path))
            .map_err(|e| drape_err("prediction", e))?;
        Prediction::new(set, format!("file {}", path.display()))
    }

    /// Writes the prediction file.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        drape_io::prediction::write_prediction(&path, &self.set)
            .map_err(|e| drape_err("prediction", e))
    }

    /// Where the set came from (cache, computed, file), as the CLI says it.
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }

    /// The garment the set was predicted for.
    #[getter]
    fn garment(&self) -> Garment {
        Garment {
            spec: self.set.garment.clone(),
        }
    }

    /// How many predicted states the set holds.
    #[getter]
    fn states(&self) -> usize {
        self.set.states.len()
    }

    /// The holds predicted (`node:N`, `mid:N-M`), each once.
    #[getter]
    fn holds(&self) -> Vec<String> {
        let mut holds = Vec::new();
        for state in &self.set.states {
            let hold = state.held.to_string();
            if !holds.contains(&hold) {
                holds.push(hold);
            }
        }
        holds
    }

    fn __repr__(&self) -> String {
        format!(
            "Prediction({}, {} states, {})",
            self.set.garment.style.name(),
            self.set.states.len(),
            self.source
        )
    }
}

/// The prediction set of `garment` by `model` ("spring", the paper's, or
/// "cloth"), with `shapes` tries per hold: read from `path` when given, else
/// from the CLI's cache (`$DRAPE_CACHE`, `$XDG_CACHE_HOME/drape`,
/// `~/.cache/drape`) and computed and stored there when missing
/// (`cache=False`: computed, never stored).
#[pyfunction]
#[pyo3(signature = (garment, model = "spring", shapes = None, path = None, cache = true))]
fn predict(
    py: Python<'_>,
    garment: &Garment,
    model: &str,
    shapes: Option<usize>,
    path: Option<PathBuf>,
    cache: bool,
) -> PyResult<Prediction> {
    let model = model
        .parse::<PredictionModel>()
        .map_err(|e| value_err(e.to_string()))?;
    let predictor = Predictor::new(model, shapes).map_err(|e| value_err(format!("shapes: {e}")))?;
    let spec = garment.spec.clone();
    let cache_dir = match cache {
        true => drape_io::prediction_cache::cache_dir_from_env(|k| std::env::var(k).ok()),
        false => None,
    };
    let (set, source) = py
        .detach(|| {
            drape_io::prediction_cache::load_prediction(
                &spec,
                predictor,
                path.as_deref(),
                cache_dir.as_deref(),
                &drape_world::hanging_shapes_at(CLOTH_MODEL_EDGE_M),
            )
        })
        .map_err(|e| drape_err("predict", e))?;
    Prediction::new(set, source.to_string())
}

// ---------------------------------------------------------------------------
// Rigs.

/// A calibrated stereo rig in the world: both cameras' lenses and poses.
#[pyclass(module = "drape._drape", frozen)]
#[derive(Clone)]
pub struct Rig {
    rig: StereoRig,
    format: String,
    notes: Vec<String>,
}

#[pymethods]
impl Rig {
    /// `world_from_left`, 4×4, metres.
    #[getter]
    fn world_from_left<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        pose_array(py, self.rig.world_from_left())
    }

    /// `world_from_right`, 4×4, metres.
    #[getter]
    fn world_from_right<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        pose_array(py, self.rig.right().world_from_camera())
    }

    /// (width, height) of both cameras' images, pixels.
    #[getter]
    fn image_size(&self) -> (u32, u32) {
        self.rig.left().image_size()
    }

    /// The left camera matrix K, 3×3.
    #[getter]
    fn k_left<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        camera_matrix(self.rig.left().intrinsics()).into_pyarray(py)
    }

    /// The right camera matrix K, 3×3.
    #[getter]
    fn k_right<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        camera_matrix(self.rig.right().intrinsics()).into_pyarray(py)
    }

    /// The distance between the cameras' centres, metres.
    #[getter]
    fn baseline_m(&self) -> f64 {
        self.rig.baseline_m()
    }

    /// The file format it was read from.
    #[getter]
    fn format(&self) -> &str {
        &self.format
    }

    /// What the reader assumed (a size taken from the images, say).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// Projects world points (N×3, metres) into both images: two N×2
    /// arrays of pixels (OpenCV's convention, NaN where a point is behind
    /// a camera or outside its image).
    #[allow(clippy::type_complexity)]
    fn project<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let np = py.import("numpy")?;
        let converted = np
            .call_method1("asarray", (points, "float64"))
            .map_err(|_| value_err("points: expected an N×3 array of numbers"))?;
        let array = converted
            .cast::<PyArray2<f64>>()
            .map_err(|_| value_err("points: expected an N×3 array"))?;
        let shape = array.shape().to_vec();
        if shape.len() != 2 || shape[1] != 3 {
            return Err(value_err(format!(
                "points: expected an N×3 array, got shape {}",
                shape_text(&shape)
            )));
        }
        let a = array.readonly().as_array().to_owned();
        let n = shape[0];
        let mut out = [
            Array2::from_elem((n, 2), f64::NAN),
            Array2::from_elem((n, 2), f64::NAN),
        ];
        for i in 0..n {
            let p = Point3::new(a[[i, 0]], a[[i, 1]], a[[i, 2]]);
            for (k, pixel) in self.rig.project_in_images(&p).into_iter().enumerate() {
                if let Some(px) = pixel {
                    out[k][[i, 0]] = px.x;
                    out[k][[i, 1]] = px.y;
                }
            }
        }
        let [l, r] = out;
        Ok((l.into_pyarray(py), r.into_pyarray(py)))
    }

    /// Writes the rig as `drape.rig/1` (with its world pose).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        drape_io::rig::write_rig(&path, &self.rig, true).map_err(|e| drape_err("rig", e))
    }

    /// Writes the cloth competition's three calibration files into `dir`.
    fn save_competition(&self, dir: PathBuf) -> PyResult<()> {
        drape_io::cloth_competition::write_rig_dir(&dir, &self.rig).map_err(|e| drape_err("rig", e))
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.rig.left().image_size();
        format!(
            "Rig({w}×{h}, baseline {:.3} m, from {})",
            self.rig.baseline_m(),
            self.format
        )
    }
}

/// Reads a rig from any format the CLI reads: `drape.rig/1`, OpenCV YAML
/// (`FILE` or `FILE#left,right`), a pair of ROS camera_info files
/// (`LEFT.yaml,RIGHT.yaml`), or a cloth competition observation folder.
/// `image_size` (width, height) serves formats that do not say it.
#[pyfunction]
#[pyo3(signature = (spec, image_size = None))]
fn load_rig(spec: &str, image_size: Option<(u32, u32)>) -> PyResult<Rig> {
    let options = drape_io::rig::RigReadOptions {
        image_size,
        ..drape_io::rig::RigReadOptions::default()
    };
    let loaded = drape_io::rig::read_rig(spec, &options).map_err(|e| drape_err("rig", e))?;
    Ok(Rig {
        rig: loaded.rig,
        format: loaded.format.name().to_string(),
        notes: loaded.notes,
    })
}

// ---------------------------------------------------------------------------
// Looks.

/// One look at the hanging garment: both images, optional depth and masks,
/// the rig and the first gripper's pose (what a robot gives the vision
/// module).
#[pyclass(module = "drape._drape", frozen)]
#[derive(Clone)]
pub struct Look {
    look: Observation,
}

#[pymethods]
impl Look {
    /// A look from arrays, checked as `estimate` checks them.
    #[new]
    #[pyo3(signature = (left, right, rig, world_from_grip, *, bgr = false, depth_left = None, depth_right = None, mask_left = None, mask_right = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        left: &Bound<'_, PyAny>,
        right: &Bound<'_, PyAny>,
        rig: &Rig,
        world_from_grip: &Bound<'_, PyAny>,
        bgr: bool,
        depth_left: Option<&Bound<'_, PyAny>>,
        depth_right: Option<&Bound<'_, PyAny>>,
        mask_left: Option<&Bound<'_, PyAny>>,
        mask_right: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Look> {
        let images = [
            rgb_image(left, "left", bgr)?,
            rgb_image(right, "right", bgr)?,
        ];
        let world_from_grip = pose(world_from_grip, "world_from_grip")?;
        let sizes = [images[0].dimensions(), images[1].dimensions()];
        let depth = per_view([depth_left, depth_right], "depth", sizes, depth_image)?;
        let masks = per_view([mask_left, mask_right], "mask", sizes, mask)?;
        // The look checks each image, mask and depth against its camera.
        let look = Observation::new(images, rig.rig.clone(), world_from_grip)
            .and_then(|look| look.with_depth(depth))
            .and_then(|look| look.with_masks(masks))
            .map_err(|e| value_err(e.to_string()))?;
        Ok(Look { look })
    }

    /// The left image, H×W×3 uint8 RGB.
    #[getter]
    fn left<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        image_array(py, &self.look.images()[0])
    }

    /// The right image, H×W×3 uint8 RGB.
    #[getter]
    fn right<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        image_array(py, &self.look.images()[1])
    }

    /// The left camera's depth, H×W float32 metres (NaN for none), or None.
    #[getter]
    fn depth_left<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f32>>>> {
        self.look.depth()[0]
            .as_ref()
            .map(|d| depth_array(py, d))
            .transpose()
    }

    /// The right camera's depth, or None.
    #[getter]
    fn depth_right<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f32>>>> {
        self.look.depth()[1]
            .as_ref()
            .map(|d| depth_array(py, d))
            .transpose()
    }

    /// The rig.
    #[getter]
    fn rig(&self) -> Rig {
        Rig {
            rig: self.look.rig().clone(),
            format: "look".into(),
            notes: Vec::new(),
        }
    }

    /// The first gripper's pose, 4×4 metres.
    #[getter]
    fn world_from_grip<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        pose_array(py, self.look.world_from_grip())
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.look.images()[0].dimensions();
        let depth = match (&self.look.depth()[0], &self.look.depth()[1]) {
            (None, None) => "no depth",
            (Some(_), None) => "left depth",
            (None, Some(_)) => "right depth",
            _ => "both depths",
        };
        format!("Look({w}×{h}, {depth})")
    }
}

/// Reads a scene folder's first look (`drape scene`: left.png, right.png,
/// rig.json, grip.json, and each camera's depth when present).
#[pyfunction]
fn read_scene(path: PathBuf) -> PyResult<Look> {
    // The look folder's reader takes each camera's depth map too.
    let look = drape_io::look::read_look(&path).map_err(|e| drape_err("scene", e))?;
    Ok(Look { look })
}

/// Reads an image file (PNG or JPEG) as H×W×3 uint8 RGB.
#[pyfunction]
fn read_image<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let image = drape_io::image::read_rgb_image(&path).map_err(|e| drape_err("image", e))?;
    image_array(py, &image)
}

/// Reads a pose file (`drape.pose/1` or a 4×4) as a 4×4 array.
#[pyfunction]
fn read_pose<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pose = drape_io::pose::read_pose(&path).map_err(|e| drape_err("pose", e))?;
    Ok(pose_array(py, &pose))
}

// ---------------------------------------------------------------------------
// The estimate.

/// A state estimate (Section IV), with the look it was made from; its JSON
/// is `estimate.json`'s.
#[pyclass(module = "drape._drape", frozen)]
pub struct Estimate {
    result: StateEstimate,
    look: Observation,
    prediction: Py<Prediction>,
    timings: drape_estimate::Timings,
    warnings: Vec<String>,
    inputs: serde_json::Value,
    seconds: f64,
}

#[pymethods]
impl Estimate {
    /// `estimate.json`'s text.
    fn _json(&self) -> String {
        let value = drape_io::estimate::estimate_to_value(
            &self.result,
            &self.timings,
            &self.warnings,
            self.inputs.clone(),
        );
        serde_json::to_string(&value).unwrap_or_default()
    }

    /// The hold decided (`node:N`, `mid:N-M`), or None.
    #[getter]
    fn held(&self) -> Option<String> {
        self.result
            .decision
            .chosen
            .as_ref()
            .map(|c| c.held.to_string())
    }

    /// The decision's confidence, 0 to 1.
    #[getter]
    fn confidence(&self) -> f64 {
        self.result.decision.confidence
    }

    /// Seconds the library's estimate took.
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    /// The look it was made from.
    #[getter]
    fn look(&self) -> Look {
        Look {
            look: self.look.clone(),
        }
    }

    /// The prediction set it was made with.
    #[getter]
    fn prediction(&self, py: Python<'_>) -> Py<Prediction> {
        self.prediction.clone_ref(py)
    }

    /// The paper's Fig. 5 overlays and the candidates' contact sheets, as
    /// the CLI writes them: a dict of file name to H×W×3 uint8 image.
    fn figures<'py>(&self, py: Python<'py>) -> PyResult<HashMap<String, Bound<'py, PyArray3<u8>>>> {
        let prediction = self.prediction.get();
        let looks = [self.look.clone()];
        let figures = prediction
            .with_estimator(procedure_of(&self.result), |estimator| {
                drape_estimate::overlay::figures(&looks, estimator, &self.result, 6)
            })
            .map_err(|e| drape_err("estimate", e))?;
        figures
            .into_iter()
            .map(|(name, image)| Ok((name.to_string(), image_array(py, &image)?)))
            .collect()
    }
}

fn procedure_of(result: &StateEstimate) -> &'static str {
    match result.procedure {
        Procedure::Paper => "paper",
        Procedure::Extended => "extended",
    }
}

fn procedure_name(procedure: &str) -> PyResult<&'static str> {
    match procedure {
        "extended" => Ok("extended"),
        "paper" => Ok("paper"),
        other => Err(value_err(format!(
            "procedure {other:?}: give \"extended\" or \"paper\""
        ))),
    }
}

/// Runs the estimate of one look with `prediction`'s estimator.
fn estimate_of(
    py: Python<'_>,
    look: Observation,
    prediction: Bound<'_, Prediction>,
    procedure: &str,
) -> PyResult<Estimate> {
    let procedure = procedure_name(procedure)?;
    let set = prediction.get();
    let looks = [look];
    let (result, seconds, timings, warnings) = py
        .detach(|| {
            set.with_estimator(procedure, |estimator| {
                let start = std::time::Instant::now();
                let result = estimator.estimate(&looks);
                let seconds = start.elapsed().as_secs_f64();
                let mut warnings = estimator.warnings().to_vec();
                for warning in looks[0].rig().report().warnings {
                    let warning = format!("the rig: {warning}");
                    if !warnings.contains(&warning) {
                        warnings.push(warning);
                    }
                }
                result.map(|r| (r, seconds, *estimator.timings(), warnings))
            })
        })
        .and_then(|r| r)
        .map_err(|e| drape_err("estimate", e))?;
    let [look] = looks;
    let inputs = serde_json::json!({
        "from": "python",
        "depth": {"left": look.depth()[0].is_some(), "right": look.depth()[1].is_some()},
        "masks": {"left": look.masks()[0].is_some(), "right": look.masks()[1].is_some()},
        "prediction": set.source,
        "prediction_states": set.set.states.len(),
    });
    Ok(Estimate {
        result,
        look,
        prediction: prediction.unbind(),
        timings,
        warnings,
        inputs,
        seconds,
    })
}

/// Section IV on one stereo pair: which state the garment hangs in and the
/// next point to hold. Images H×W×3 uint8 (RGB; `bgr=True` for OpenCV's
/// arrays), the rig, the first gripper's pose (4×4, metres), the
/// prediction set; optional depth (H×W float32 metres along each camera's
/// axis, NaN or 0 for none) and masks (H×W, non-zero = garment).
#[pyfunction]
#[pyo3(signature = (left, right, rig, world_from_grip, prediction, *, bgr = false, depth_left = None, depth_right = None, mask_left = None, mask_right = None, procedure = "extended"))]
#[allow(clippy::too_many_arguments)]
fn estimate(
    py: Python<'_>,
    left: &Bound<'_, PyAny>,
    right: &Bound<'_, PyAny>,
    rig: &Rig,
    world_from_grip: &Bound<'_, PyAny>,
    prediction: Bound<'_, Prediction>,
    bgr: bool,
    depth_left: Option<&Bound<'_, PyAny>>,
    depth_right: Option<&Bound<'_, PyAny>>,
    mask_left: Option<&Bound<'_, PyAny>>,
    mask_right: Option<&Bound<'_, PyAny>>,
    procedure: &str,
) -> PyResult<Estimate> {
    let look = Look::new(
        left,
        right,
        rig,
        world_from_grip,
        bgr,
        depth_left,
        depth_right,
        mask_left,
        mask_right,
    )?;
    estimate_of(py, look.look, prediction, procedure)
}

/// Section IV on a `Look` (from the cell, a scene folder or a competition
/// folder).
#[pyfunction]
#[pyo3(signature = (look, prediction, *, procedure = "extended"))]
fn estimate_look(
    py: Python<'_>,
    look: &Look,
    prediction: Bound<'_, Prediction>,
    procedure: &str,
) -> PyResult<Estimate> {
    estimate_of(py, look.look.clone(), prediction, procedure)
}

// ---------------------------------------------------------------------------
// The grasp.

/// A grasp plan (Section V); its JSON is `grasp.json`'s.
#[pyclass(module = "drape._drape", frozen)]
pub struct Plan {
    plan: GraspPlan,
    look: Observation,
    seconds: f64,
}

#[pymethods]
impl Plan {
    /// `grasp.json`'s text.
    fn _json(&self) -> String {
        let value = drape_io::grasp::grasp_to_value(
            &self.plan,
            self.seconds,
            serde_json::json!({"from": "python"}),
        );
        serde_json::to_string(&value).unwrap_or_default()
    }

    /// One of the plan's poses as a 4×4 array: `world_from_grasp`,
    /// `world_from_pre_grasp` or `world_from_goal`.
    fn pose<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pose = match name {
            "world_from_grasp" => &self.plan.world_from_grasp,
            "world_from_pre_grasp" => &self.plan.world_from_pre_grasp,
            "world_from_goal" => &self.plan.world_from_goal,
            other => {
                return Err(value_err(format!(
                    "pose {other:?}: give world_from_grasp, world_from_pre_grasp or world_from_goal"
                )));
            }
        };
        Ok(pose_array(py, pose))
    }

    /// The grasp in the cloth competition's convention (`grasp_pose.json`),
    /// 4×4.
    fn competition_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        pose_array(
            py,
            &drape_io::grasp::competition_grasp_pose(&self.plan.world_from_grasp),
        )
    }

    /// Writes the competition's `grasp_pose.json`.
    fn write_competition(&self, path: PathBuf) -> PyResult<()> {
        drape_io::grasp::write_competition_grasp(&path, &self.plan.world_from_grasp)
            .map_err(|e| drape_err("grasp", e))
    }

    /// The grasp frame drawn on both images (as `grasp_left.png`,
    /// `grasp_right.png`).
    #[allow(clippy::type_complexity)]
    fn figures<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray3<u8>>, Bound<'py, PyArray3<u8>>)> {
        let [l, r] = drape_grasp::overlay::grasp_figures(&self.look, &self.plan);
        Ok((image_array(py, &l)?, image_array(py, &r)?))
    }

    /// The grasped node (1-based), or None for the lowest point.
    #[getter]
    fn node(&self) -> Option<u32> {
        match &self.plan.target {
            PointKind::TargetPart { node, .. } => Some(node.0),
            PointKind::LowestPoint => None,
        }
    }
}

fn grasp_params(jaw_depth: Option<f64>) -> PyResult<GraspParams> {
    let mut params = GraspParams::default();
    if let Some(depth) = jaw_depth {
        if !(depth.is_finite() && (0.0..=0.2).contains(&depth)) {
            return Err(value_err(format!(
                "jaw_depth {depth}: give a depth from 0 to 0.2 m"
            )));
        }
        params.jaw_depth_m = depth;
    }
    Ok(params)
}

/// Section V on an estimate: where the second gripper takes the garment.
/// `jaw_depth` (metres, default 0.025) is how far inside the cloth the grip
/// origin lies.
#[pyfunction]
#[pyo3(signature = (estimate, *, jaw_depth = None))]
fn plan_grasp(py: Python<'_>, estimate: &Estimate, jaw_depth: Option<f64>) -> PyResult<Plan> {
    let params = grasp_params(jaw_depth)?;
    let prediction = estimate.prediction.get();
    let (set, model) = (prediction.set.clone(), prediction.model.clone());
    let (plan, seconds) = py
        .detach(|| {
            let start = std::time::Instant::now();
            drape_grasp::plan_grasp(&estimate.look, &estimate.result, &set, &model, &params)
                .map(|plan| (plan, start.elapsed().as_secs_f64()))
        })
        .map_err(|e| {
            DrapeError::new_err(format!(
                "grasp: {}: {}",
                verdict_line(&estimate.result),
                error_line(&e)
            ))
        })?;
    Ok(Plan {
        plan,
        look: estimate.look.clone(),
        seconds,
    })
}

fn verdict_line(result: &StateEstimate) -> String {
    match &result.decision.chosen {
        Some(chosen) => format!(
            "{}, confidence {:.2} ({})",
            chosen.held, result.decision.confidence, result.decision.reason
        ),
        None => format!("no decision: {}", result.decision.reason),
    }
}

// ---------------------------------------------------------------------------
// The verdict.

/// Section VI: after the second gripper closed at `world_from_second`
/// (default: the plan's grasp pose), whether `look` (taken then) shows the
/// garment held as the estimate and the plan expect. A dict of the
/// `Verdict`'s fields.
#[pyfunction]
#[pyo3(signature = (look, estimate, plan, world_from_second = None))]
fn verify<'py>(
    py: Python<'py>,
    look: &Look,
    estimate: &Estimate,
    plan: &Plan,
    world_from_second: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let second = match world_from_second {
        Some(p) => pose(p, "world_from_second")?,
        None => plan.plan.world_from_grasp,
    };
    let Some(chosen) = estimate.result.decision.chosen.as_ref() else {
        return Err(value_err("verify: the estimate decided no state"));
    };
    let Some(node) = plan.node() else {
        return Err(value_err(
            "verify: the plan grasps the lowest point, not a node the model can hold",
        ));
    };
    let prediction = estimate.prediction.get();
    let (set, model) = (prediction.set.clone(), prediction.model.clone());
    let state = set.states[chosen.index].clone();
    let mirror = plan.plan.mirror.kept;
    let first = estimate.look.world_from_grip();
    let at = Point3::from(second.translation.vector);
    let look = look.look.clone();
    let verdict = py
        .detach(|| {
            let expected = drape_verify::Expectation::two_holds(
                &model,
                &state,
                mirror,
                first,
                node as usize - 1,
                &at,
                &drape_physics::spring_model::HangParams::default(),
            )?;
            drape_verify::verify(&look, &expected, &drape_verify::VerifyParams::default())
        })
        .map_err(|e| drape_err("verify", e))?;
    let value = serde_json::to_value(&verdict).map_err(|e| DrapeError::new_err(e.to_string()))?;
    py_json(py, &value)
}

// ---------------------------------------------------------------------------
// The competition.

fn arm(name: &str) -> PyResult<Arm> {
    name.parse::<Arm>()
        .map_err(|e| value_err(format!("holding: {e}")))
}

/// Reads a cloth competition observation folder: the `Look` (the holding
/// arm's TCP as the first gripper, `depth_map.tiff` as the left depth) and
/// both arms' TCP poses (4×4, left and right).
#[pyfunction]
#[pyo3(signature = (dir, *, holding = "left"))]
#[allow(clippy::type_complexity)]
fn read_competition<'py>(
    py: Python<'py>,
    dir: PathBuf,
    holding: &str,
) -> PyResult<(Look, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
    let holding = arm(holding)?;
    let observation = py
        .detach(|| drape_io::cloth_competition::read_observation_dir(&dir, holding))
        .map_err(|e| drape_err("competition", e))?;
    Ok((
        Look {
            look: observation.look,
        },
        pose_array(py, &observation.world_from_tcp[0]),
        pose_array(py, &observation.world_from_tcp[1]),
    ))
}

/// Writes a look as a cloth competition observation folder (its images,
/// rig, left depth; the holding arm's TCP from the look's grip and the
/// other arm at `other_tcp`).
#[pyfunction]
#[pyo3(signature = (dir, look, *, holding = "left", other_tcp = None))]
fn write_competition(
    dir: PathBuf,
    look: &Look,
    holding: &str,
    other_tcp: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let holding = arm(holding)?;
    let other = match other_tcp {
        Some(p) => pose(p, "other_tcp")?,
        None => Pose::identity(),
    };
    drape_io::cloth_competition::write_observation_dir(&dir, &look.look, holding, &other)
        .map_err(|e| drape_err("competition", e))
}

/// The grip frame of a TCP pose (4×4): the competition's TCP turned by
/// `TCP_FROM_GRIP_TURN_RAD` about its Z (see `drape competition`).
#[pyfunction]
fn grip_of_tcp<'py>(
    py: Python<'py>,
    world_from_tcp: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let tcp = pose(world_from_tcp, "world_from_tcp")?;
    Ok(pose_array(
        py,
        &drape_io::cloth_competition::world_from_grip_of_tcp(&tcp),
    ))
}

/// What `drape competition` does, in one call: reads the folder, estimates,
/// plans, and writes `estimate.json`, `grasp.json` and the competition's
/// `grasp_pose.json` into `out` (default `DIR/grasp`; `out=False` writes
/// nothing). The prediction set defaults to the spring model's, cached.
#[pyfunction]
#[pyo3(signature = (dir, garment, *, holding = "left", prediction = None, out = None, jaw_depth = None))]
fn competition(
    py: Python<'_>,
    dir: PathBuf,
    garment: &Garment,
    holding: &str,
    prediction: Option<Bound<'_, Prediction>>,
    out: Option<&Bound<'_, PyAny>>,
    jaw_depth: Option<f64>,
) -> PyResult<(Estimate, Plan)> {
    let params = grasp_params(jaw_depth)?;
    let out: Option<PathBuf> = match out {
        None => Some(dir.join("grasp")),
        Some(v) if v.is_instance_of::<pyo3::types::PyBool>() => match v.extract::<bool>()? {
            false => None,
            true => Some(dir.join("grasp")),
        },
        Some(v) => Some(v.extract::<PathBuf>()?),
    };
    let holding_arm = arm(holding)?;
    let prediction = match prediction {
        Some(p) => p,
        None => Bound::new(py, predict(py, garment, "spring", None, None, true)?)?,
    };
    if prediction.get().set.garment.style != garment.spec.style {
        return Err(value_err(format!(
            "prediction: the set is of a {}, the garment a {}",
            prediction.get().set.garment.style.name(),
            garment.spec.style.name()
        )));
    }
    let observation = py
        .detach(|| drape_io::cloth_competition::read_observation_dir(&dir, holding_arm))
        .map_err(|e| drape_err("competition", e))?;
    let estimate = estimate_of(py, observation.look, prediction, "extended")?;
    let plan = plan_grasp(py, &estimate, Some(params.jaw_depth_m))?;
    if let Some(out) = out {
        let write = || -> Result<(), Box<dyn std::error::Error>> {
            drape_io::file_error::create_folder(&out)?;
            let path = |f: &str| out.join(f);
            let mut inputs = estimate.inputs.clone();
            inputs["observation"] = serde_json::json!(dir.display().to_string());
            inputs["holding"] = serde_json::json!(holding_arm.name());
            drape_io::estimate::write_estimate(
                path("estimate.json"),
                &estimate.result,
                &estimate.timings,
                &estimate.warnings,
                inputs.clone(),
            )?;
            drape_io::grasp::write_grasp(path("grasp.json"), &plan.plan, plan.seconds, inputs)?;
            drape_io::grasp::write_competition_grasp(
                path("grasp_pose.json"),
                &plan.plan.world_from_grasp,
            )?;
            Ok(())
        };
        write().map_err(|e| DrapeError::new_err(format!("competition: {e}")))?;
    }
    Ok((estimate, plan))
}

// ---------------------------------------------------------------------------
// The simulated cell.

/// The simulated cell: a dense cloth garment held by the first gripper, two
/// grippers, the stereo rig mounted facing the first hold, the renderer.
/// Every action advances the robot's clock (`clock_s`); `truth()` is the
/// ground truth, which a vision module never reads.
#[pyclass(module = "drape._drape", frozen)]
pub struct Cell {
    cell: Mutex<drape_world::Cell>,
}

impl Cell {
    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut drape_world::Cell) -> T + Send,
    ) -> T {
        py.detach(|| {
            let mut cell = self.cell.lock().unwrap_or_else(|p| p.into_inner());
            f(&mut cell)
        })
    }
}

fn cell_err(e: drape_world::WorldError) -> PyErr {
    drape_err("cell", e)
}

#[pymethods]
impl Cell {
    /// Holds `garment` at `hold` (`node:N`, `mid:N-M`, `uv:U,V`) with the
    /// first gripper and lets it settle (seconds to a minute). `seed` draws
    /// the sensor noise; `material` overrides the garment's; `edge` is the
    /// cloth mesh's edge in metres (0.015 default, 0.03 about four times
    /// faster); `size` the images' (width, height); `build` "sheet" or
    /// "sewn"; `depth=False` renders no sensor depth.
    #[new]
    #[pyo3(signature = (garment, hold = "node:10", *, seed = 0, material = None, edge = None, size = (640, 480), build = "sheet", depth = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        garment: &Garment,
        hold: &str,
        seed: u64,
        material: Option<&str>,
        edge: Option<f64>,
        size: (u32, u32),
        build: &str,
        depth: bool,
    ) -> PyResult<Cell> {
        let hold = hold
            .parse::<HoldSpec>()
            .map_err(|e| value_err(e.to_string()))?;
        let mut spec = garment.spec.clone();
        if let Some(name) = material {
            spec.material = Material::preset(name).map_err(|e| value_err(e.to_string()))?;
        }
        let (w, h) = size;
        if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
            return Err(value_err(format!(
                "size ({w}, {h}): width and height must be 16..8192 pixels"
            )));
        }
        let mut params = drape_world::scene::SceneParams::default();
        params.rig = params.rig.with_image_size(w, h);
        if let Some(edge) = edge {
            if !(edge.is_finite() && (0.005..=0.1).contains(&edge)) {
                return Err(value_err(format!("edge {edge}: give 0.005 to 0.1 m")));
            }
            params.world.edge_m = edge;
        }
        params.world.build = build
            .parse()
            .map_err(|e| value_err(format!("build {build:?}: {e}")))?;
        if !depth {
            params.render.depth = None;
        }
        let cell = py
            .detach(|| drape_world::Cell::hold(&spec, hold, &params, seed))
            .map_err(cell_err)?;
        Ok(Cell {
            cell: Mutex::new(cell),
        })
    }

    /// One look as a robot's cameras and arm give it (no masks, sensor
    /// depth when rendered).
    fn observe(&self, py: Python<'_>) -> PyResult<Look> {
        let look = self.with(py, |c| c.observe()).map_err(cell_err)?;
        Ok(Look { look })
    }

    /// Where gripper `hand` ("first" or "second") is, 4×4, or None before
    /// it was ever placed.
    fn gripper_pose<'py>(
        &self,
        py: Python<'py>,
        hand: &str,
    ) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let hand = self::hand(hand)?;
        let cell = self.cell.lock().unwrap_or_else(|p| p.into_inner());
        Ok(Robot::gripper_pose(&*cell, hand).map(|p| pose_array(py, &p)))
    }

    /// Whether gripper `hand` holds cloth.
    fn holds(&self, hand: &str) -> PyResult<bool> {
        let hand = self::hand(hand)?;
        let cell = self.cell.lock().unwrap_or_else(|p| p.into_inner());
        Ok(Robot::holds(&*cell, hand))
    }

    /// Moves gripper `hand` to `world_from_grip` (4×4, metres): an open
    /// one at once, a holding one gradually, carrying the cloth.
    fn move_gripper(
        &self,
        py: Python<'_>,
        hand: &str,
        world_from_grip: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let hand = self::hand(hand)?;
        let target = pose(world_from_grip, "world_from_grip")?;
        self.with(py, |c| Robot::move_gripper(c, hand, &target))
            .map_err(cell_err)
    }

    /// Closes gripper `hand` where it is; True when it caught cloth.
    fn close(&self, py: Python<'_>, hand: &str) -> PyResult<bool> {
        let hand = self::hand(hand)?;
        self.with(py, |c| Robot::close(c, hand)).map_err(cell_err)
    }

    /// Opens gripper `hand`; the garment settles.
    fn open(&self, py: Python<'_>, hand: &str) -> PyResult<()> {
        let hand = self::hand(hand)?;
        self.with(py, |c| Robot::open(c, hand)).map_err(cell_err)
    }

    /// Turns the garment by `degrees` about the vertical through the first
    /// gripper (counter-clockwise seen from above).
    fn turn(&self, py: Python<'_>, degrees: f64) -> PyResult<()> {
        if !(degrees.is_finite() && degrees.abs() <= 360.0) {
            return Err(value_err(format!(
                "turn {degrees}: give degrees, -360 to 360"
            )));
        }
        self.with(py, |c| c.turn_first_gripper(degrees.to_radians()))
            .map_err(cell_err)
    }

    /// The ground truth now, as the scene's `truth.json` holds it.
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let truth = self.with(py, |c| drape_scenes::truth_json(&c.truth()));
        py_json(py, &truth)
    }

    /// The rig, fixed since the hold.
    #[getter]
    fn rig(&self) -> Rig {
        let cell = self.cell.lock().unwrap_or_else(|p| p.into_inner());
        Rig {
            rig: cell.rig().clone(),
            format: "cell".into(),
            notes: Vec::new(),
        }
    }

    /// The robot's clock, seconds since the hold.
    #[getter]
    fn clock_s(&self) -> f64 {
        let cell = self.cell.lock().unwrap_or_else(|p| p.into_inner());
        Robot::clock_s(&*cell)
    }

    /// A copy that goes on from the same state.
    fn copy(&self, py: Python<'_>) -> Cell {
        let clone = self.with(py, |c| c.clone());
        Cell {
            cell: Mutex::new(clone),
        }
    }
}

/// The extension module.
#[pymodule]
fn _drape(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DrapeError", m.py().get_type::<DrapeError>())?;
    m.add(
        "TCP_FROM_GRIP_TURN_RAD",
        drape_io::cloth_competition::TCP_FROM_GRIP_TURN_RAD,
    )?;
    m.add_class::<Garment>()?;
    m.add_class::<Prediction>()?;
    m.add_class::<Rig>()?;
    m.add_class::<Look>()?;
    m.add_class::<Estimate>()?;
    m.add_class::<Plan>()?;
    m.add_class::<Cell>()?;
    m.add_function(wrap_pyfunction!(predict, m)?)?;
    m.add_function(wrap_pyfunction!(load_rig, m)?)?;
    m.add_function(wrap_pyfunction!(read_scene, m)?)?;
    m.add_function(wrap_pyfunction!(read_image, m)?)?;
    m.add_function(wrap_pyfunction!(read_pose, m)?)?;
    m.add_function(wrap_pyfunction!(estimate, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_look, m)?)?;
    m.add_function(wrap_pyfunction!(plan_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(read_competition, m)?)?;
    m.add_function(wrap_pyfunction!(write_competition, m)?)?;
    m.add_function(wrap_pyfunction!(grip_of_tcp, m)?)?;
    m.add_function(wrap_pyfunction!(competition, m)?)?;
    Ok(())
}
