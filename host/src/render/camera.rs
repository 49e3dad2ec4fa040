//! The one camera model every input kind renders through: the viewer's eye as the optics configuration
//! defines it.
//!
//! The MPI's pixel grid is the SLM's (`width` x `height` pixels of pitch `p`, pixel `(i, j)` centred at
//! `(i + 1/2, j + 1/2)`, principal point at the grid's centre). The eyepiece fixes how a pixel maps to a
//! viewing direction:
//!
//! - **telecentric** (eye at the back focal plane): a point `x` off axis on any layer is seen at
//!   `tan(theta) = x / f`, whatever the layer's distance, so every layer has the same focal length in
//!   pixels, `f / p` (28.87 mm / 10.8 um = 2673 px by default: 26.9 degrees across 1280 pixels).
//! - **thin-lens** (eye at the lens): a layer `d_i = f / (D_i f + 1)` in front of the lens is seen at
//!   `tan(theta) = x / d_i`, so layer `i` has its own focal length in pixels, `d_i / p`.
//!
//! A scene point at camera coordinates `(x, y, z)` (the camera looks along -Z with +Y up, glTF's
//! convention) has depth `z_eye = -z`, diopter `D = 1 / z_eye` and, on layer `i`, pixel coordinates
//! `u = c_x + F_i x / z_eye`, `v = c_y - F_i y / z_eye`.

use rph_core::optics::{EyepieceModel, Optics};

/// A 3-vector of f64.
pub type Vec3 = [f64; 3];

pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub(crate) fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}
pub(crate) fn normalise(a: Vec3) -> Option<Vec3> {
    let n = norm(a);
    (n.is_finite() && n > 1e-300).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Where the eye is and where it looks: `camera = rot (world - eye)`; rows of `rot` are the camera's
/// right (+X), up (+Y) and backward (+Z) axes in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Eye position, world metres.
    pub eye: Vec3,
    /// World-to-camera rotation (orthonormal rows).
    pub rot: [Vec3; 3],
}

impl Default for Pose {
    /// The eye at the origin looking along -Z with +Y up (glTF's camera convention).
    fn default() -> Self {
        Pose { eye: [0.0; 3], rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] }
    }
}

impl Pose {
    /// The eye at `eye` looking at `target` with `up` as the image's up direction; `None` when the view
    /// direction is zero or parallel to `up`.
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Option<Pose> {
        let f = normalise(sub(target, eye))?;
        let r = normalise(cross(f, up))?;
        let u = cross(r, f);
        Some(Pose { eye, rot: [r, u, [-f[0], -f[1], -f[2]]] })
    }

    /// A pose from a camera-to-world matrix (column-major 4 x 4, glTF's layout): its translation is the
    /// eye, its rotation (columns normalised, so a uniform or axis scale is ignored) the orientation.
    pub fn from_camera_to_world(m: &[[f64; 4]; 4]) -> Option<Pose> {
        let cols = [[m[0][0], m[0][1], m[0][2]], [m[1][0], m[1][1], m[1][2]], [m[2][0], m[2][1], m[2][2]]];
        let x = normalise(cols[0])?;
        let y = normalise(cols[1])?;
        let z = normalise(cols[2])?;
        // Orthogonality check: a sheared camera has no meaning here.
        if dot(x, y).abs() > 1e-6 || dot(x, z).abs() > 1e-6 || dot(y, z).abs() > 1e-6 {
            return None;
        }
        Some(Pose { eye: [m[3][0], m[3][1], m[3][2]], rot: [x, y, z] })
    }

    /// World point to camera coordinates.
    pub fn to_camera(&self, p: Vec3) -> Vec3 {
        let d = sub(p, self.eye);
        [dot(self.rot[0], d), dot(self.rot[1], d), dot(self.rot[2], d)]
    }

    /// Camera direction to world direction.
    pub fn dir_to_world(&self, d: Vec3) -> Vec3 {
        let r = &self.rot;
        [
            r[0][0] * d[0] + r[1][0] * d[1] + r[2][0] * d[2],
            r[0][1] * d[0] + r[1][1] * d[1] + r[2][1] * d[2],
            r[0][2] * d[0] + r[1][2] * d[1] + r[2][2] * d[2],
        ]
    }
}

/// Why no camera could be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// A single-plane configuration fixes no eyepiece focal length.
    #[error(
        "the optics have a single layer (no diopter range), so no eyepiece focal length and no field of view: give a diopter range"
    )]
    NoFocalLength,
    /// Eye, target and up do not define a view.
    #[error(
        "--camera-eye, --camera-target and --camera-up do not define a view (eye = target, or up parallel to the view direction)"
    )]
    Degenerate,
}

/// The viewer's camera: the pose, the SLM's pixel grid and each layer's focal length in pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Where the eye is.
    pub pose: Pose,
    /// Pixels per row (the SLM's).
    pub width: usize,
    /// Rows (the SLM's).
    pub height: usize,
    /// Principal point, pixels (the grid's centre: `width / 2`, `height / 2`).
    pub cx: f64,
    /// Principal point row.
    pub cy: f64,
    /// Focal length in pixels of each layer (all equal for the telecentric eyepiece).
    pub focal_px: Vec<f64>,
    /// Diopter of each layer, layer 0 first (the optics' layer table).
    pub diopters: Vec<f64>,
}

impl Camera {
    /// The camera of `optics` at `pose`.
    pub fn from_optics(optics: &Optics, pose: Pose) -> Result<Camera, CameraError> {
        let f = optics.focal_length().ok_or(CameraError::NoFocalLength)?;
        let p = optics.pitch();
        let diopters: Vec<f64> = optics.layers().map(|l| l.diopter).collect();
        let focal_px = diopters
            .iter()
            .map(|&d| match optics.eyepiece() {
                EyepieceModel::Telecentric => f / p,
                EyepieceModel::ThinLens => f / (d * f + 1.0) / p,
            })
            .collect();
        let (width, height) = (optics.width() as usize, optics.height() as usize);
        Ok(Camera { pose, width, height, cx: width as f64 / 2.0, cy: height as f64 / 2.0, focal_px, diopters })
    }

    /// A camera with explicit intrinsics (tests, reference renders): one focal length for every layer.
    pub fn simple(pose: Pose, width: usize, height: usize, focal_px: f64, diopters: Vec<f64>) -> Camera {
        let focal_px = vec![focal_px; diopters.len()];
        Camera { pose, width, height, cx: width as f64 / 2.0, cy: height as f64 / 2.0, focal_px, diopters }
    }

    /// The same camera with a single layer (focal length of layer `layer`): a plain, unsliced render.
    pub fn single_layer(&self, layer: usize) -> Camera {
        Camera { focal_px: vec![self.focal_px[layer]], diopters: vec![self.diopters[layer]], ..self.clone() }
    }

    /// Smallest focal length in pixels over the layers: the widest field of view.
    pub fn min_focal(&self) -> f64 {
        self.focal_px.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Largest focal length in pixels over the layers.
    pub fn max_focal(&self) -> f64 {
        self.focal_px.iter().copied().fold(0.0, f64::max)
    }

    /// Half the horizontal and vertical field of view (radians) at the widest layer.
    pub fn half_fov(&self) -> (f64, f64) {
        let f = self.min_focal();
        ((self.width as f64 / 2.0 / f).atan(), (self.height as f64 / 2.0 / f).atan())
    }

    /// Pixel coordinates of camera point `c` on layer `layer`, with its diopter; `None` behind the eye.
    pub fn project(&self, c: Vec3, layer: usize) -> Option<(f64, f64, f64)> {
        let z = -c[2];
        if z <= 0.0 {
            return None;
        }
        let f = self.focal_px[layer];
        Some((self.cx + f * c[0] / z, self.cy - f * c[1] / z, 1.0 / z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::optics::OpticsParams;

    #[test]
    fn default_optics_give_the_telecentric_field_of_view() {
        let optics = OpticsParams::default().validate().unwrap();
        let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
        // f = sqrt(5 mm / 6 D) = 28.87 mm, p = 10.8 um: F = 2673.0 px for every layer.
        let f = (0.005f64 / 6.0).sqrt() / 10.8e-6;
        assert!(cam.focal_px.iter().all(|&g| (g - f).abs() < 1e-9));
        let fov = 2.0 * cam.half_fov().0.to_degrees();
        assert!((fov - 26.93).abs() < 0.01, "{fov}");
        // A point 1 m ahead and 0.1 m right: u = 640 + F * 0.1.
        let (u, v, d) = cam.project([0.1, 0.0, -1.0], 3).unwrap();
        assert!((u - (640.0 + 0.1 * f)).abs() < 1e-9 && (v - 400.0).abs() < 1e-12 && (d - 1.0).abs() < 1e-15);
    }

    #[test]
    fn thin_lens_layers_have_their_own_focal_length() {
        let params = OpticsParams { eyepiece: EyepieceModel::ThinLens, ..OpticsParams::default() };
        let optics = params.validate().unwrap();
        let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
        let f = optics.focal_length().unwrap();
        // Layer 0 (0 D) sits at the focal plane: F_0 = f / p; the 6 D layer at f / (6 f + 1).
        assert!((cam.focal_px[0] - f / 10.8e-6).abs() < 1e-6);
        assert!((cam.focal_px[20] - f / (6.0 * f + 1.0) / 10.8e-6).abs() < 1e-6);
    }

    #[test]
    fn look_at_points_minus_z_at_the_target() {
        let pose = Pose::look_at([1.0, 2.0, 3.0], [1.0, 2.0, 1.0], [0.0, 1.0, 0.0]).unwrap();
        let c = pose.to_camera([1.0, 2.0, 1.0]);
        assert!(c[0].abs() < 1e-12 && c[1].abs() < 1e-12 && (c[2] + 2.0).abs() < 1e-12);
        assert!(Pose::look_at([0.0; 3], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]).is_none());
    }
}
