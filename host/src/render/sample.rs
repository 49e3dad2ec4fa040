//! The project's sample scene: a textured floor and back wall, boxes and spheres at depths from 5 D to
//! 0.3 D, and a small red sphere fully hidden behind the near-centre box in the centre view. Written as a
//! `.glb` (one mesh node per object, each with its own translation, and a camera node at the origin)
//! and as Gaussian splats of the same surfaces (`.ply`).
//!
//! Coordinates: metres, the eye at the origin looking along -Z, +Y up.

use super::camera::Vec3;
use super::mesh::{Material, Texture, TriMesh};
use super::ply::Splats;
use crate::io::image::{Depth, encode_png, linear_to_srgb};

/// One object of the sample: a mesh in local coordinates, its translation and material.
#[derive(Clone, Debug)]
pub struct Object {
    /// Name (for the glTF node).
    pub name: &'static str,
    /// Local positions.
    pub positions: Vec<Vec3>,
    /// Texture coordinates.
    pub uvs: Vec<[f32; 2]>,
    /// Counter-clockwise triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Node translation.
    pub translation: Vec3,
    /// Linear base colour.
    pub colour: [f32; 3],
    /// Uses the checker texture.
    pub textured: bool,
}

/// The hidden sphere's centre and radius (world): behind the near box, in the 1.2 D layer.
pub const HIDDEN_CENTRE: Vec3 = [-0.04, -0.02, -0.80];
/// Its radius, metres.
pub const HIDDEN_RADIUS: f64 = 0.018;
/// The box that hides it: centre and half size.
pub const OCCLUDER_CENTRE: Vec3 = [-0.04, -0.02, -0.50];
/// Half the occluder's edge, metres.
pub const OCCLUDER_HALF: f64 = 0.03;

fn quad(name: &'static str, corners: [Vec3; 4], uv_repeat: f32, colour: [f32; 3], textured: bool) -> Object {
    let uvs = vec![[0.0, uv_repeat], [uv_repeat, uv_repeat], [uv_repeat, 0.0], [0.0, 0.0]];
    Object {
        name,
        positions: corners.to_vec(),
        uvs,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        translation: [0.0; 3],
        colour,
        textured,
    }
}

fn cuboid(name: &'static str, centre: Vec3, half: Vec3, yaw: f64, colour: [f32; 3]) -> Object {
    let (s, c) = yaw.sin_cos();
    let rot = |p: Vec3| [c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]];
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut uvs = Vec::new();
    // Six faces, each four corners counter-clockwise seen from outside.
    let faces: [(Vec3, Vec3, Vec3); 6] = [
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
    ];
    for (n, u, v) in faces {
        let base = positions.len() as u32;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = [0, 1, 2].map(|k| (n[k] + a * u[k] + b * v[k]) * half[k]);
            positions.push(rot(p));
            uvs.push([(a as f32 + 1.0) / 2.0, (1.0 - b as f32) / 2.0]);
        }
        triangles.push([base, base + 1, base + 2]);
        triangles.push([base, base + 2, base + 3]);
    }
    Object { name, positions, uvs, triangles, translation: centre, colour, textured: false }
}

fn sphere(name: &'static str, centre: Vec3, r: f64, colour: [f32; 3]) -> Object {
    let (slices, stacks) = (32usize, 20usize);
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..=stacks {
        let theta = std::f64::consts::PI * j as f64 / stacks as f64;
        for i in 0..=slices {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / slices as f64;
            positions.push([r * theta.sin() * phi.cos(), r * theta.cos(), -r * theta.sin() * phi.sin()]);
            uvs.push([i as f32 / slices as f32, j as f32 / stacks as f32]);
        }
    }
    let mut triangles = Vec::new();
    let row = slices as u32 + 1;
    for j in 0..stacks as u32 {
        for i in 0..slices as u32 {
            let (a, b, c, d) = (j * row + i, j * row + i + 1, (j + 1) * row + i, (j + 1) * row + i + 1);
            if j > 0 {
                triangles.push([a, c, b]);
            }
            if j + 1 < stacks as u32 {
                triangles.push([b, c, d]);
            }
        }
    }
    Object { name, positions, uvs, triangles, translation: centre, colour, textured: false }
}

/// The sample's objects.
pub fn objects() -> Vec<Object> {
    let floor_y = -0.12;
    vec![
        quad(
            "floor",
            [[-1.0, floor_y, -0.2], [1.0, floor_y, -0.2], [1.0, floor_y, -3.4], [-1.0, floor_y, -3.4]],
            8.0,
            [0.9; 3],
            true,
        ),
        quad(
            "wall",
            [[-1.0, floor_y, -3.4], [1.0, floor_y, -3.4], [1.0, 0.7, -3.4], [-1.0, 0.7, -3.4]],
            6.0,
            [0.6, 0.7, 0.9],
            true,
        ),
        cuboid("occluder", OCCLUDER_CENTRE, [OCCLUDER_HALF; 3], 0.0, [0.2, 0.6, 0.25]),
        sphere("hidden", HIDDEN_CENTRE, HIDDEN_RADIUS, [0.9, 0.1, 0.1]),
        sphere("near_sphere", [0.045, 0.025, -0.30], 0.02, [0.95, 0.8, 0.2]),
        cuboid("mid_box", [0.16, -0.06, -1.5], [0.06, 0.06, 0.06], 0.5, [0.8, 0.4, 0.7]),
        sphere("far_sphere", [-0.35, 0.02, -2.4], 0.14, [0.3, 0.5, 0.95]),
        cuboid("tall_box", [0.45, 0.1, -2.9], [0.08, 0.22, 0.08], -0.3, [0.95, 0.55, 0.3]),
        sphere("closest", [-0.02, 0.02, -0.2], 0.006, [1.0, 1.0, 1.0]),
    ]
}

/// The checker texture of the floor and wall: 64 x 64, two tones (linear).
pub fn checker() -> Texture {
    let n = 64;
    let texels = (0..n * n)
        .map(|i| {
            let (x, y) = (i % n, i / n);
            if ((x / 8) + (y / 8)) % 2 == 0 { [0.75, 0.72, 0.65] } else { [0.18, 0.2, 0.25] }
        })
        .collect();
    Texture { width: n, height: n, texels }
}

/// The sample as a [`TriMesh`] (what reading the `.glb` must give).
pub fn mesh() -> TriMesh {
    let mut m = TriMesh { textures: vec![checker()], ..TriMesh::default() };
    for o in objects() {
        let mat =
            m.add_material(Material { colour: o.colour, texture: o.textured.then_some(0), double_sided: o.textured });
        let base = m.positions.len() as u32;
        m.positions.extend(o.positions.iter().map(|p| [0, 1, 2].map(|k| p[k] + o.translation[k])));
        m.uvs.extend_from_slice(&o.uvs);
        for t in &o.triangles {
            m.triangles.push(t.map(|i| base + i));
            m.tri_material.push(mat);
        }
    }
    m
}

/// The sample as GLB bytes: one buffer (positions, texture coordinates, indices, the checker PNG),
/// one mesh and node per object (translation in the node), a camera node at the origin.
pub fn glb() -> Vec<u8> {
    glb_of(objects())
}

/// A benchmark mesh of about 100 k triangles: the sample plus a rippled 224 x 224 height field
/// (99 458 triangles) filling the view from 0.3 m to 3 m.
pub fn bench_objects() -> Vec<Object> {
    let mut objs = objects();
    let n = 224usize;
    let mut positions = Vec::with_capacity(n * n);
    let mut uvs = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
            let z = -0.3 - 2.7 * v;
            let x = (u - 0.5) * 0.6 * -z;
            let y = -0.1 * -z + 0.02 * -z * ((u * 40.0).sin() * (v * 30.0).cos());
            positions.push([x, y, z]);
            uvs.push([u as f32 * 4.0, v as f32 * 4.0]);
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n as u32 - 1 {
        for i in 0..n as u32 - 1 {
            let (a, b, c, d) =
                (j * n as u32 + i, j * n as u32 + i + 1, (j + 1) * n as u32 + i, (j + 1) * n as u32 + i + 1);
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    objs.push(Object {
        name: "terrain",
        positions,
        uvs,
        triangles,
        translation: [0.0; 3],
        colour: [0.7, 0.8, 0.6],
        textured: true,
    });
    objs
}

/// About 1 M Gaussians of SH degree 3 (random, seeded) spread through the view from 0.2 m to 5 m,
/// each 1 to 4 pixels across at the default display: the splat benchmark.
pub fn bench_splats(count: usize) -> Splats {
    let mut rng = crate::rng::SplitMix64::new(7);
    let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut s = Splats { degree: 3, ..Splats::default() };
    for _ in 0..count {
        let z = 0.2 + 4.8 * u();
        let (x, y) = ((u() - 0.5) * 0.5 * z, (u() - 0.5) * 0.32 * z);
        s.position.push([x as f32, y as f32, -z as f32]);
        s.opacity.push((0.3 + 0.69 * u()) as f32);
        let px = z / 2673.0;
        s.scale.push([0, 1, 2].map(|_| ((0.5 + 1.5 * u()) * px) as f32));
        let q = [u() - 0.5, u() - 0.5, u() - 0.5, u() - 0.5];
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-9);
        s.rotation.push(q.map(|v| (v / n) as f32));
        for k in 0..16 {
            let amp = if k == 0 { 1.5 } else { 0.2 };
            s.sh.push([0, 1, 2].map(|_| ((u() - 0.5) * amp) as f32));
        }
    }
    s
}

/// GLB bytes of `objects` (see [`glb`]).
pub fn glb_of(objects: Vec<Object>) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    let mut materials = Vec::new();
    let align = |bin: &mut Vec<u8>| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
    };
    for (i, o) in objects.into_iter().enumerate() {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        let start = bin.len();
        for p in &o.positions {
            for k in 0..3 {
                let v = p[k] as f32;
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
        views.push(serde_json::json!({"buffer": 0, "byteOffset": start, "byteLength": bin.len() - start}));
        accessors.push(serde_json::json!({"bufferView": views.len() - 1, "componentType": 5126, "count": o.positions.len(), "type": "VEC3", "min": lo, "max": hi}));
        let start = bin.len();
        for t in &o.uvs {
            bin.extend_from_slice(&t[0].to_le_bytes());
            bin.extend_from_slice(&t[1].to_le_bytes());
        }
        views.push(serde_json::json!({"buffer": 0, "byteOffset": start, "byteLength": bin.len() - start}));
        accessors.push(serde_json::json!({"bufferView": views.len() - 1, "componentType": 5126, "count": o.uvs.len(), "type": "VEC2"}));
        let start = bin.len();
        for t in &o.triangles {
            for &v in t {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
        views.push(serde_json::json!({"buffer": 0, "byteOffset": start, "byteLength": bin.len() - start}));
        accessors.push(serde_json::json!({"bufferView": views.len() - 1, "componentType": 5125, "count": o.triangles.len() * 3, "type": "SCALAR"}));
        let a = accessors.len();
        meshes.push(serde_json::json!({"name": o.name, "primitives": [{"attributes": {"POSITION": a - 3, "TEXCOORD_0": a - 2}, "indices": a - 1, "material": i}]}));
        let mut pbr =
            serde_json::json!({"baseColorFactor": [o.colour[0], o.colour[1], o.colour[2], 1.0], "metallicFactor": 0.0});
        if o.textured {
            pbr["baseColorTexture"] = serde_json::json!({"index": 0});
        }
        materials.push(serde_json::json!({"name": o.name, "pbrMetallicRoughness": pbr, "doubleSided": o.textured}));
        nodes.push(serde_json::json!({"name": o.name, "mesh": i, "translation": o.translation}));
    }
    let t = checker();
    let srgb: Vec<f32> = t.texels.iter().flat_map(|c| c.map(linear_to_srgb)).collect();
    let png = encode_png(t.width, t.height, 3, Depth::Eight, &srgb).expect("checker encodes");
    align(&mut bin);
    let start = bin.len();
    bin.extend_from_slice(&png);
    views.push(serde_json::json!({"buffer": 0, "byteOffset": start, "byteLength": png.len()}));
    align(&mut bin);
    nodes.push(serde_json::json!({"name": "eye", "camera": 0}));
    let root: Vec<usize> = (0..nodes.len()).collect();
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "rph render --write-sample"},
        "scene": 0,
        "scenes": [{"nodes": root}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
        "images": [{"bufferView": views.len() - 1, "mimeType": "image/png"}],
        "samplers": [{}],
        "textures": [{"sampler": 0, "source": 0}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.3, "znear": 0.01}}],
    });
    let mut js = serde_json::to_vec(&json).expect("json");
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    let total = 12 + 8 + js.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// The sample's surfaces as flat Gaussians: on each triangle a grid of discs `spacing * depth` apart
/// (depth = distance from the origin), each with tangent scales 0.6 spacing and a thin normal scale,
/// opacity 0.98, colour = the surface's (sRGB, as 3DGS stores it) in the DC term.
pub fn splats(spacing: f64) -> Splats {
    let m = mesh();
    let mut s = Splats { degree: 0, ..Splats::default() };
    for (t, &mi) in m.triangles.iter().zip(&m.tri_material) {
        let p = t.map(|i| m.positions[i as usize]);
        let uv = t.map(|i| m.uvs[i as usize]);
        let mat = &m.materials[mi as usize];
        let e1 = super::camera::sub(p[1], p[0]);
        let e2 = super::camera::sub(p[2], p[0]);
        let n = super::camera::cross(e1, e2);
        let area2 = super::camera::norm(n);
        if area2 <= 0.0 {
            continue;
        }
        let centre = [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
        let h = spacing * super::camera::norm(centre).max(0.1);
        let (l1, l2) = (super::camera::norm(e1), super::camera::norm(e2));
        let (n1, n2) = ((l1 / h).ceil().max(1.0) as usize, (l2 / h).ceil().max(1.0) as usize);
        // Orthonormal frame (a along e1, b in-plane, c normal): the disc's rotation.
        let a = super::camera::normalise(e1).expect("edge");
        let c = super::camera::normalise(n).expect("normal");
        let b = super::camera::cross(c, a);
        let q = quaternion([a, b, c]);
        for i in 0..n1 {
            for j in 0..n2 {
                let (u, v) = ((i as f64 + 0.5) / n1 as f64, (j as f64 + 0.5) / n2 as f64);
                if u + v > 1.0 {
                    continue;
                }
                let pos = [0, 1, 2].map(|k| p[0][k] + u * e1[k] + v * e2[k]);
                let tuv =
                    [0, 1].map(|k| uv[0][k] + u as f32 * (uv[1][k] - uv[0][k]) + v as f32 * (uv[2][k] - uv[0][k]));
                let tex = mat.texture.map_or([1.0; 3], |ti| m.textures[ti].sample(tuv[0], tuv[1]));
                let lin = [0, 1, 2].map(|k| mat.colour[k] * tex[k]);
                let dc = lin.map(|v| (linear_to_srgb(v) - 0.5) / super::splat::SH_C0);
                let step = [l1 / n1 as f64, l2 / n2 as f64];
                let sd = 0.6 * step[0].max(step[1]);
                s.position.push(pos.map(|v| v as f32));
                s.opacity.push(0.98);
                s.scale.push([sd as f32, sd as f32, (sd * 0.02) as f32]);
                s.rotation.push(q);
                s.sh.push(dc);
            }
        }
    }
    s
}

/// The unit quaternion (w, x, y, z) of the rotation whose columns are `cols`.
fn quaternion(cols: [Vec3; 3]) -> [f32; 4] {
    let m = |r: usize, c: usize| cols[c][r];
    let tr = m(0, 0) + m(1, 1) + m(2, 2);
    let q = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [0.25 * s, (m(2, 1) - m(1, 2)) / s, (m(0, 2) - m(2, 0)) / s, (m(1, 0) - m(0, 1)) / s]
    } else if m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2) {
        let s = (1.0 + m(0, 0) - m(1, 1) - m(2, 2)).sqrt() * 2.0;
        [(m(2, 1) - m(1, 2)) / s, 0.25 * s, (m(0, 1) + m(1, 0)) / s, (m(0, 2) + m(2, 0)) / s]
    } else if m(1, 1) > m(2, 2) {
        let s = (1.0 + m(1, 1) - m(0, 0) - m(2, 2)).sqrt() * 2.0;
        [(m(0, 2) - m(2, 0)) / s, (m(0, 1) + m(1, 0)) / s, 0.25 * s, (m(1, 2) + m(2, 1)) / s]
    } else {
        let s = (1.0 + m(2, 2) - m(0, 0) - m(1, 1)).sqrt() * 2.0;
        [(m(1, 0) - m(0, 1)) / s, (m(0, 2) + m(2, 0)) / s, (m(1, 2) + m(2, 1)) / s, 0.25 * s]
    };
    q.map(|v| v as f32)
}
