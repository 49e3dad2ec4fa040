//! glTF 2.0 (`.gltf` with embedded or side-by-side buffers, or `.glb`) into a [`TriMesh`], through the
//! `gltf` crate (which parses the JSON and checks every accessor against its buffer's declared length).
//!
//! Read: the default scene (or the first), its node tree with TRS or matrix transforms, triangle
//! primitives (`TRIANGLES` mode; strips, fans, lines and points are skipped and counted), POSITION,
//! TEXCOORD_0, indices, `pbrMetallicRoughness.baseColorFactor` and `baseColorTexture` (PNG only, sRGB
//! decoded to linear), `doubleSided`, and the first camera node's pose (its field of view is not used:
//! the display's eyepiece fixes the field of view). Unlit: lights and the metallic-roughness model are
//! ignored. External buffers and images must be plain relative names beside the file (no `..`, no
//! absolute paths, no URL schemes other than `data:`).

use std::path::{Component, Path};

use base64::Engine as _;

use super::camera::Pose;
use super::mesh::{Material, Texture, TriMesh};
use super::{RenderError, read_input};
use crate::io::image::{PngLimits, decode_png_with, srgb_to_linear};

/// Most triangles a scene may instance (node reuse multiplies a mesh): 50 M.
pub const MAX_TRIANGLES: usize = 50_000_000;
/// Deepest node tree walked (a validated glTF has no cycles; this bounds a hostile one anyway).
const MAX_DEPTH: usize = 64;

/// Reads `path` (`.gltf` or `.glb`).
pub fn load(path: &Path) -> Result<TriMesh, RenderError> {
    let bytes = read_input(path)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_bytes(&bytes, path, &|name: &str| read_beside(&base, name, path))
}

/// Resolves a relative URI beside the glTF file.
fn read_beside(base: &Path, name: &str, origin: &Path) -> Result<Vec<u8>, RenderError> {
    check_relative(name, origin)?;
    read_input(&base.join(name))
}

/// A URI that is not `data:` must be a plain relative file name (no scheme, no `..`, not absolute).
fn check_relative(name: &str, origin: &Path) -> Result<(), RenderError> {
    let rel = Path::new(name);
    if name.is_empty() || name.contains(':') || !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        return Err(RenderError::input(
            origin,
            format!("URI '{name}': expected a data: URI or a plain relative file name"),
        ));
    }
    Ok(())
}

fn decode_data_uri(uri: &str, origin: &Path) -> Option<Result<Vec<u8>, RenderError>> {
    let rest = uri.strip_prefix("data:")?;
    let Some((head, data)) = rest.split_once(',') else {
        return Some(Err(RenderError::input(origin, "data: URI without a comma")));
    };
    if !head.ends_with(";base64") {
        return Some(Err(RenderError::input(origin, "data: URI: expected base64 encoding")));
    }
    Some(
        base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| RenderError::input(origin, format!("data: URI: bad base64 ({e})"))),
    )
}

/// Refuses a GLB whose header's total length is shorter than the 12-byte header itself or longer than
/// the file: the `gltf` crate (1.4) subtracts the header size from that length unchecked, which panics
/// with overflow checks on (found by the `gltf_mpi` fuzz target).
fn check_glb_header(bytes: &[u8], origin: &Path) -> Result<(), RenderError> {
    const HEADER: usize = 12;
    if bytes.len() < HEADER || &bytes[..4] != b"glTF" {
        return Ok(()); // JSON glTF, or too short for a GLB: the crate's own checks apply
    }
    let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    if length < HEADER || length > bytes.len() {
        return Err(RenderError::input(
            origin,
            format!(
                "not a valid glTF 2.0 / GLB file: its header says {length} bytes, expected 12..={} (the file's length)",
                bytes.len()
            ),
        ));
    }
    Ok(())
}

type Resolver<'a> = &'a dyn Fn(&str) -> Result<Vec<u8>, RenderError>;

/// Parses glTF or GLB bytes; `resolve` reads external files named by URIs (tests and fuzzing pass one
/// that refuses). Never panics on malformed input.
pub fn from_bytes(bytes: &[u8], origin: &Path, resolve: Resolver) -> Result<TriMesh, RenderError> {
    check_glb_header(bytes, origin)?;
    let gltf = gltf::Gltf::from_slice(bytes)
        .map_err(|e| RenderError::input(origin, format!("not a valid glTF 2.0 / GLB file: {e}")))?;
    let doc = &gltf.document;
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for b in doc.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf
                .blob
                .clone()
                .ok_or_else(|| RenderError::input(origin, "buffer refers to a GLB BIN chunk the file does not have"))?,
            gltf::buffer::Source::Uri(uri) => match decode_data_uri(uri, origin) {
                Some(r) => r?,
                None => {
                    check_relative(uri, origin)?;
                    resolve(uri)?
                }
            },
        };
        if data.len() < b.length() {
            return Err(RenderError::input(
                origin,
                format!("buffer {} has {} bytes, its declared byteLength is {}", b.index(), data.len(), b.length()),
            ));
        }
        buffers.push(data);
    }
    let mut out = TriMesh::default();
    // Materials: one per glTF material, plus the default material last.
    let mut textures: Vec<Option<usize>> = vec![None; doc.images().count()];
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let f = pbr.base_color_factor();
        let texture = match pbr.base_color_texture() {
            Some(info) if info.tex_coord() == 0 => {
                let image = info.texture().source();
                let slot = image.index();
                if textures[slot].is_none() {
                    let t = load_image(&image, &buffers, origin, resolve)?;
                    out.textures.push(t);
                    textures[slot] = Some(out.textures.len() - 1);
                }
                textures[slot]
            }
            _ => None,
        };
        let colour = [f[0], f[1], f[2]].map(|v| if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 });
        out.materials.push(Material { colour, texture, double_sided: m.double_sided() });
    }
    let default_material = out.add_material(Material { colour: [1.0; 3], texture: None, double_sided: false });
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let Some(scene) = scene else {
        return Err(RenderError::input(origin, "no scene: expected at least one scene with nodes"));
    };
    let mut walk = Walk { out: &mut out, buffers: &buffers, origin, default_material, skipped: 0 };
    for node in scene.nodes() {
        walk.node(&node, &IDENTITY, 0)?;
    }
    if out.triangles.is_empty() {
        return Err(RenderError::input(origin, "the scene has no triangles to render"));
    }
    out.check().map_err(|e| RenderError::input(origin, e.to_string()))?;
    Ok(out)
}

const IDENTITY: [[f64; 4]; 4] =
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

/// Column-major product `a b`.
fn mul(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut m = [[0.0; 4]; 4];
    for (c, col) in m.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    m
}

fn apply(m: &[[f64; 4]; 4], p: [f32; 3]) -> [f64; 3] {
    let p = p.map(f64::from);
    [0, 1, 2].map(|r| m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r])
}

fn det3(m: &[[f64; 4]; 4]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2]) - m[1][0] * (m[0][1] * m[2][2] - m[2][1] * m[0][2])
        + m[2][0] * (m[0][1] * m[1][2] - m[1][1] * m[0][2])
}

struct Walk<'a> {
    out: &'a mut TriMesh,
    buffers: &'a [Vec<u8>],
    origin: &'a Path,
    default_material: u32,
    skipped: usize,
}

impl Walk<'_> {
    fn node(&mut self, node: &gltf::Node, parent: &[[f64; 4]; 4], depth: usize) -> Result<(), RenderError> {
        if depth > MAX_DEPTH {
            return Err(RenderError::input(self.origin, format!("node tree deeper than {MAX_DEPTH}")));
        }
        let local = node.transform().matrix().map(|c| c.map(f64::from));
        let world = mul(parent, &local);
        if node.camera().is_some() && self.out.camera.is_none() {
            let pose = Pose::from_camera_to_world(&world).ok_or_else(|| {
                RenderError::input(self.origin, format!("camera node {}: transform is not a rotation", node.index()))
            })?;
            self.out.camera = Some(pose);
        }
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                self.primitive(&prim, &world)?;
            }
        }
        for child in node.children() {
            self.node(&child, &world, depth + 1)?;
        }
        Ok(())
    }

    fn primitive(&mut self, prim: &gltf::Primitive, world: &[[f64; 4]; 4]) -> Result<(), RenderError> {
        if prim.mode() != gltf::mesh::Mode::Triangles {
            self.skipped += 1;
            return Ok(());
        }
        let buffers = self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let Some(positions) = reader.read_positions() else {
            return Err(RenderError::input(self.origin, "a triangle primitive without POSITION"));
        };
        let positions: Vec<[f32; 3]> = positions.collect();
        let n = positions.len();
        let uvs: Vec<[f32; 2]> = match reader.read_tex_coords(0) {
            Some(t) => t.into_f32().collect(),
            None => vec![[0.0; 2]; n],
        };
        if uvs.len() != n {
            return Err(RenderError::input(self.origin, "TEXCOORD_0 and POSITION differ in count"));
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        if indices.iter().any(|&i| i as usize >= n) {
            return Err(RenderError::input(self.origin, format!("an index past the primitive's {n} vertices")));
        }
        let tris = indices.len() / 3;
        if self.out.triangles.len() + tris > MAX_TRIANGLES {
            return Err(RenderError::input(self.origin, format!("more than {MAX_TRIANGLES} triangles once instanced")));
        }
        let material = prim.material().index().map_or(self.default_material, |i| i as u32);
        let flip = det3(world) < 0.0;
        let base = self.out.positions.len() as u32;
        self.out.positions.extend(positions.iter().map(|&p| apply(world, p)));
        self.out.uvs.extend_from_slice(&uvs);
        for t in indices.chunks_exact(3) {
            let t = if flip { [t[0], t[2], t[1]] } else { [t[0], t[1], t[2]] };
            self.out.triangles.push(t.map(|i| base + i));
            self.out.tri_material.push(material);
        }
        Ok(())
    }
}

fn load_image(
    image: &gltf::Image,
    buffers: &[Vec<u8>],
    origin: &Path,
    resolve: Resolver,
) -> Result<Texture, RenderError> {
    let bytes = match image.source() {
        gltf::image::Source::View { view, mime_type } => {
            if mime_type != "image/png" {
                return Err(RenderError::input(
                    origin,
                    format!("image {}: {mime_type}: only PNG textures are read", image.index()),
                ));
            }
            let data = &buffers[view.buffer().index()];
            let end = view.offset().checked_add(view.length()).filter(|&e| e <= data.len());
            let Some(end) = end else {
                return Err(RenderError::input(
                    origin,
                    format!("image {}: buffer view outside its buffer", image.index()),
                ));
            };
            data[view.offset()..end].to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => match decode_data_uri(uri, origin) {
            Some(r) => r?,
            None => {
                check_relative(uri, origin)?;
                resolve(uri)?
            }
        },
    };
    let what = format!("{} (image {})", origin.display(), image.index());
    let limits = PngLimits { max_side: 16_384, max_pixels: 1 << 26 };
    let png = decode_png_with(&bytes, &what, limits).map_err(|e| {
        RenderError::input(origin, format!("image {}: expected a PNG texture: {}", image.index(), e.problem))
    })?;
    let (w, h) = png.rgba.shape();
    let texels = png.rgba.data().iter().map(|p| [p[0], p[1], p[2]].map(srgb_to_linear)).collect();
    Ok(Texture { width: w, height: h, texels })
}
