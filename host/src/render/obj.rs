//! Wavefront OBJ (+ MTL) into a [`TriMesh`], through the `tobj` crate (polygons fanned to triangles).
//!
//! Read: `v`, `vt`, faces, `mtllib` (a plain relative name beside the OBJ), `usemtl`; MTL `Kd` (taken as
//! linear RGB) and `map_Kd` (a PNG beside the MTL, sRGB decoded to linear). OBJ has no units (metres
//! are assumed: `--scale` converts) and no face culling flag (both faces are drawn). OBJ's `v = 0` is the
//! bottom of a texture, so `v` is flipped into glTF's top-down convention.

use std::io::Cursor;
use std::path::{Component, Path};

use super::mesh::{Material, Texture, TriMesh};
use super::{RenderError, read_input};
use crate::io::image::{PngLimits, decode_png_with, srgb_to_linear};

/// Reads `path` and the MTL and textures it names.
pub fn load(path: &Path) -> Result<TriMesh, RenderError> {
    let bytes = read_input(path)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_bytes(&bytes, path, &|name: &str| {
        let rel = Path::new(name);
        if !rel.components().all(|c| matches!(c, Component::Normal(_))) {
            return Err(RenderError::input(
                path,
                format!("'{name}': expected a plain relative file name beside the OBJ"),
            ));
        }
        read_input(&base.join(rel))
    })
}

type Resolver<'a> = &'a dyn Fn(&str) -> Result<Vec<u8>, RenderError>;

/// Refuses an MTL colour line (`Ka`, `Kd`, `Ks`, `Ke`) with fewer than three values: `tobj` (4.0)
/// unwraps a three-element conversion there and panics (found by the `obj_mesh` fuzz target).
fn check_mtl(bytes: &[u8], origin: &Path) -> Result<(), RenderError> {
    for (n, line) in String::from_utf8_lossy(bytes).lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next()
            && words.count() < 3
        {
            return Err(RenderError::input(origin, format!("line {}: {key} needs three numbers (r g b)", n + 1)));
        }
    }
    Ok(())
}

/// Parses OBJ bytes; `resolve` reads the MTL and texture files it names. Never panics on malformed input.
pub fn from_bytes(bytes: &[u8], origin: &Path, resolve: Resolver) -> Result<TriMesh, RenderError> {
    let options = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
    let mtl_error = std::cell::RefCell::new(None);
    let loaded = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |p| {
        let name = p.to_string_lossy().to_string();
        match resolve(&name).and_then(|b| check_mtl(&b, Path::new(&name)).map(|()| b)) {
            Ok(b) => tobj::load_mtl_buf(&mut Cursor::new(b)),
            Err(e) => {
                *mtl_error.borrow_mut() = Some(e);
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    });
    let (models, materials) = loaded
        .map_err(|e| RenderError::input(origin, format!("not a valid OBJ file ({e}): expected v / vt / f lines")))?;
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let materials = materials.map_err(|e| RenderError::input(origin, format!("its MTL file is not valid: {e}")))?;
    let mut out = TriMesh::default();
    for m in &materials {
        let colour = m.diffuse.unwrap_or([0.8; 3]).map(|v| if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 });
        let texture = match &m.diffuse_texture {
            Some(name) => {
                let bytes = resolve(name.trim())?;
                let what = format!("{} ({name})", origin.display());
                let png = decode_png_with(&bytes, &what, PngLimits { max_side: 16_384, max_pixels: 1 << 26 })
                    .map_err(|e| RenderError::input(origin, format!("map_Kd {name}: expected a PNG: {}", e.problem)))?;
                let (w, h) = png.rgba.shape();
                let texels = png.rgba.data().iter().map(|p| [p[0], p[1], p[2]].map(srgb_to_linear)).collect();
                out.textures.push(Texture { width: w, height: h, texels });
                Some(out.textures.len() - 1)
            }
            None => None,
        };
        out.materials.push(Material { colour, texture, double_sided: true });
    }
    let default_material = out.add_material(Material::default());
    for model in &models {
        let mesh = &model.mesh;
        let n = mesh.positions.len() / 3;
        let has_uv = mesh.texcoords.len() / 2 == n && n > 0;
        let base = out.positions.len() as u32;
        out.positions.extend(mesh.positions.chunks_exact(3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]));
        if has_uv {
            out.uvs.extend(mesh.texcoords.chunks_exact(2).map(|t| [t[0], 1.0 - t[1]]));
        } else {
            out.uvs.extend(std::iter::repeat_n([0.0f32; 2], n));
        }
        let material = mesh.material_id.filter(|&i| i < materials.len()).map_or(default_material, |i| i as u32);
        for t in mesh.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize >= n) {
                return Err(RenderError::input(origin, format!("a face index past the {n} vertices")));
            }
            out.triangles.push([base + t[0], base + t[1], base + t[2]]);
            out.tri_material.push(material);
        }
    }
    if out.triangles.is_empty() {
        return Err(RenderError::input(origin, "no faces: expected at least one 'f' line with three vertices"));
    }
    out.check().map_err(|e| RenderError::input(origin, e.to_string()))?;
    Ok(out)
}
