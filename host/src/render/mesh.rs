//! The triangle scene every mesh reader produces: world-space triangles with a base colour per material,
//! optionally textured, and the file's camera pose if it has one.

use super::camera::{Pose, Vec3};

/// A texture in linear light (decoded from sRGB), sampled bilinearly with wrap-around (glTF's default
/// sampler, and what OBJ files assume).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Texels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Linear RGB, row-major, row 0 at the top (v = 0 in glTF's convention).
    pub texels: Vec<[f32; 3]>,
}

impl Texture {
    /// Bilinear lookup at texture coordinates (u, v) with wrap-around; v = 0 is the top row.
    pub fn sample(&self, u: f32, v: f32) -> [f32; 3] {
        let (w, h) = (self.width as f32, self.height as f32);
        let x = u * w - 0.5;
        let y = v * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f32, n: usize| (i as i64).rem_euclid(n as i64) as usize;
        let (xa, xb) = (wrap(x0, self.width), wrap(x0 + 1.0, self.width));
        let (ya, yb) = (wrap(y0, self.height), wrap(y0 + 1.0, self.height));
        let t = |x: usize, y: usize| self.texels[y * self.width + x];
        let (a, b, c, d) = (t(xa, ya), t(xb, ya), t(xa, yb), t(xb, yb));
        let mut out = [0.0; 3];
        for k in 0..3 {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            out[k] = top + (bottom - top) * fy;
        }
        out
    }
}

/// A surface's look: unlit base colour (linear), times its texture when it has one.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Linear RGB base colour factor, each in [0, 1].
    pub colour: [f32; 3],
    /// Index into [`TriMesh::textures`].
    pub texture: Option<usize>,
    /// Both faces drawn (false: back faces, wound clockwise as seen, are culled, as glTF prescribes).
    pub double_sided: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material { colour: [0.8, 0.8, 0.8], texture: None, double_sided: true }
    }
}

/// World-space triangles (metres), counter-clockwise front faces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Texture coordinates, one per vertex (zero when the file has none).
    pub uvs: Vec<[f32; 2]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
    /// Material index of each triangle.
    pub tri_material: Vec<u32>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Textures.
    pub textures: Vec<Texture>,
    /// The file's camera (the first camera node of the scene), if any.
    pub camera: Option<Pose>,
}

/// A broken invariant of a [`TriMesh`] (the reader adds the file's name).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// Not one texture coordinate per vertex.
    #[error("{uvs} texture coordinates for {vertices} vertices")]
    Uvs {
        /// Texture coordinates.
        uvs: usize,
        /// Vertices.
        vertices: usize,
    },
    /// Not one material per triangle.
    #[error("a triangle without a material")]
    Unmaterialised,
    /// A vertex index past the vertices.
    #[error("triangle {triangle:?} indexes past the {vertices} vertices")]
    Index {
        /// The triangle.
        triangle: [u32; 3],
        /// Vertices.
        vertices: usize,
    },
    /// A material index past the materials.
    #[error("a triangle names a missing material")]
    Material,
    /// A texture index past the textures.
    #[error("a material names a missing texture")]
    Texture,
    /// A NaN or infinite coordinate.
    #[error("vertex {0:?} is not finite")]
    NotFinite(Vec3),
}

impl TriMesh {
    /// Adds a material and returns its index.
    pub fn add_material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }

    /// Adds one triangle from three positions and texture coordinates.
    pub fn push_triangle(&mut self, p: [Vec3; 3], uv: [[f32; 2]; 3], material: u32) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&p);
        self.uvs.extend_from_slice(&uv);
        self.triangles.push([base, base + 1, base + 2]);
        self.tri_material.push(material);
    }

    /// Multiplies every position by `s` (unit conversion, `--scale`).
    pub fn scale(&mut self, s: f64) {
        for p in &mut self.positions {
            *p = [p[0] * s, p[1] * s, p[2] * s];
        }
        if let Some(c) = &mut self.camera {
            c.eye = [c.eye[0] * s, c.eye[1] * s, c.eye[2] * s];
        }
    }

    /// Axis-aligned bounds of the vertices used by triangles; `None` without triangles.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for t in &self.triangles {
            for &i in t {
                let p = self.positions[i as usize];
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        (!self.triangles.is_empty()).then_some((lo, hi))
    }

    /// Checks the invariants the rasteriser relies on: indices in range, one material per triangle,
    /// materials' textures present, finite positions. Readers call it before returning.
    pub fn check(&self) -> Result<(), MeshError> {
        if self.uvs.len() != self.positions.len() {
            return Err(MeshError::Uvs { uvs: self.uvs.len(), vertices: self.positions.len() });
        }
        if self.tri_material.len() != self.triangles.len() {
            return Err(MeshError::Unmaterialised);
        }
        let n = self.positions.len();
        if let Some(t) = self.triangles.iter().find(|t| t.iter().any(|&i| i as usize >= n)) {
            return Err(MeshError::Index { triangle: *t, vertices: n });
        }
        if self.tri_material.iter().any(|&m| m as usize >= self.materials.len()) {
            return Err(MeshError::Material);
        }
        if self.materials.iter().any(|m| m.texture.is_some_and(|t| t >= self.textures.len())) {
            return Err(MeshError::Texture);
        }
        if let Some(p) = self.positions.iter().find(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(MeshError::NotFinite(*p));
        }
        Ok(())
    }
}
