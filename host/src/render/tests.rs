//! Tests of the renderers against analytic cases, with the tolerances derived in the comments.

use std::path::Path;

use indicatif::ProgressBar;
use rph_core::optics::{Optics, OpticsParams};

use super::camera::{Camera, Pose};
use super::composite::{composite_planes, over_black, psnr};
use super::mesh::{Material, Texture, TriMesh};
use super::raster::{LayerPlanes, render_mesh};
use super::slab::{SlabMode, Slabs};
use super::*;

/// The default display at a quarter of its size: 320 x 200 pixels 4 x larger, so the same field of view.
fn quarter_optics() -> Optics {
    let p = OpticsParams::default();
    OpticsParams { width: 320, height: 200, pitch_m: p.pitch_m * 4.0, ..p }.validate().unwrap()
}

fn tiny_optics() -> Optics {
    let p = OpticsParams::default();
    OpticsParams { width: 160, height: 100, pitch_m: p.pitch_m * 8.0, ..p }.validate().unwrap()
}

pub(super) fn hidden() -> ProgressBar {
    ProgressBar::hidden()
}

fn nonempty(layers: &[LayerPlanes]) -> Vec<usize> {
    (0..layers.len()).filter(|&i| layers[i].alpha.iter().any(|&a| a > 0.0)).collect()
}

/// Number of the 4 sample positions (k + 1/2) / 4 of pixel `i` that lie in [lo, hi).
fn samples_in(i: usize, lo: f64, hi: f64) -> usize {
    (0..4).filter(|k| (lo..hi).contains(&(i as f64 + (*k as f64 + 0.5) / 4.0))).count()
}

fn overlap(i: usize, lo: f64, hi: f64) -> f64 {
    ((i as f64 + 1.0).min(hi) - (i as f64).max(lo)).max(0.0)
}

/// A fronto-parallel rectangle spanning pixel coordinates [u0, u1) x [v0, v1) at depth `d`.
pub(super) fn rect_mesh(cam: &Camera, d: f64, u: (f64, f64), v: (f64, f64), colour: [f32; 3]) -> TriMesh {
    let f = cam.focal_px[0];
    let x = |u: f64| (u - cam.cx) * d / f;
    let y = |v: f64| (cam.cy - v) * d / f;
    let mut m = TriMesh::default();
    let mat = m.add_material(Material { colour, texture: None, double_sided: false });
    let (a, b, c, e) = ([x(u.0), y(v.1), -d], [x(u.1), y(v.1), -d], [x(u.1), y(v.0), -d], [x(u.0), y(v.0), -d]);
    m.push_triangle([a, b, c], [[0.0; 2]; 3], mat);
    m.push_triangle([a, c, e], [[0.0; 2]; 3], mat);
    m
}

#[test]
fn fronto_parallel_quad_lands_in_its_layer_with_a_one_pixel_edge() {
    let optics = tiny_optics();
    let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
    let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Hard);
    let d = 1.0 / 2.1; // layer 7's diopter
    let (u, v) = ((50.3, 110.75), (20.4, 70.9));
    let layers = render_mesh(&rect_mesh(&cam, d, u, v, [0.2, 0.5, 0.9]), &cam, &slabs, &hidden());
    assert_eq!(nonempty(&layers), vec![7]);
    let l = &layers[7];
    for py in 0..cam.height {
        for px in 0..cam.width {
            let a = l.alpha[py * cam.width + px];
            // The 4 x 4 sample grid predicts the coverage exactly: (samples inside in x) (in y) / 16.
            let predicted = (samples_in(px, u.0, u.1) * samples_in(py, v.0, v.1)) as f32 / 16.0;
            // f32 vertex positions move an edge by ~1e-5 px, far from any sample (samples sit 1/8 px
            // from these edges at the nearest).
            assert!((a - predicted).abs() < 1e-6, "pixel ({px}, {py}): alpha {a}, predicted {predicted}");
            // Against the exact area: a sample pitch of 1/4 px estimates a 1-D fraction within 1/8; a corner
            // pixel multiplies two such estimates: (f + 1/8)(g + 1/8) - f g <= 1/4 + 1/64.
            let area = overlap(px, u.0, u.1) * overlap(py, v.0, v.1);
            assert!((a as f64 - area).abs() <= 0.25 + 1.0 / 64.0 + 1e-9);
            let inside = px > 50 && px < 110 && py > 20 && py < 70;
            if inside {
                assert_eq!(a, 1.0);
            }
            let edge_pixel = (px == 50 || px == 110) && py > 20 && py < 70;
            if edge_pixel {
                // Exactly one pixel of partial coverage at the left and right edges.
                assert!(a > 0.0 && a < 1.0, "{px} {py}: {a}");
            }
            if a > 0.0 {
                let c = [l.colour[0][py * cam.width + px], l.colour[1][py * cam.width + px]];
                assert!((c[0] - 0.2).abs() < 1e-6 && (c[1] - 0.5).abs() < 1e-6);
            }
        }
    }
    // Left edge at u = 50.3: pixel 50 has 3 of its 4 sample columns inside (50.375, 50.625, 50.875).
    assert_eq!(l.alpha[40 * cam.width + 50], 0.75);
    // Right edge at u = 110.75: pixel 110's sample columns 110.125, .375, .625 are inside.
    assert_eq!(l.alpha[40 * cam.width + 110], 0.75);
    assert_eq!(l.alpha[40 * cam.width + 49], 0.0);
    assert_eq!(l.alpha[40 * cam.width + 111], 0.0);
}

#[test]
fn linear_split_puts_a_quad_between_layers_into_both() {
    let optics = tiny_optics();
    let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
    let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Linear);
    // 2.175 D: a quarter of the way from layer 7 (2.1 D) to layer 8 (2.4 D).
    let layers =
        render_mesh(&rect_mesh(&cam, 1.0 / 2.175, (40.0, 120.0), (20.0, 80.0), [1.0; 3]), &cam, &slabs, &hidden());
    assert_eq!(nonempty(&layers), vec![7, 8]);
    let i = 50 * cam.width + 80;
    // Nearer layer: weight t = 0.25 (f32 diopter interpolation: ~1e-6 relative); farther layer: 1.
    assert!((layers[8].alpha[i] - 0.25).abs() < 1e-4, "{}", layers[8].alpha[i]);
    assert!((layers[7].alpha[i] - 1.0).abs() < 1e-6);
    // Composited, the quad's colour is whole again.
    let c = composite_planes(&layers);
    assert!((c[0][i] - 1.0).abs() < 1e-6);
}

#[test]
fn textures_are_perspective_correct() {
    let optics = tiny_optics();
    let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
    let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Hard);
    // A ramp texture: texel x holds (x + 1/2) / 256, so bilinear lookup returns u itself inside.
    let n = 256;
    let tex = Texture { width: n, height: 1, texels: (0..n).map(|x| [(x as f32 + 0.5) / n as f32; 3]).collect() };
    let mut m = TriMesh { textures: vec![tex], ..TriMesh::default() };
    let mat = m.add_material(Material { colour: [1.0; 3], texture: Some(0), double_sided: true });
    // A floor-like plane receding from 0.3 m to 3 m: u runs along depth, strongly foreshortened.
    let (y, z0, z1) = (-0.05, -0.3, -3.0);
    let (a, b, c, e) = ([-1.0, y, z0], [1.0, y, z0], [1.0, y, z1], [-1.0, y, z1]);
    m.push_triangle([a, b, c], [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]], mat);
    m.push_triangle([a, c, e], [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]], mat);
    let layers = render_mesh(&m, &cam, &slabs, &hidden());
    let f = cam.focal_px[0];
    let mut checked = 0;
    for l in &layers {
        for py in 0..cam.height {
            let px = cam.width / 2;
            let i = py * cam.width + px;
            if l.alpha[i] < 1.0 {
                continue;
            }
            // The ray through the pixel centre meets the plane y = -0.05 at depth z = -0.05 f / (cy - v).
            let ty = (cam.cy - (py as f64 + 0.5)) / f;
            let z = y / ty;
            let u = (z - (-z0)) / (-z1 - -z0);
            let expect = u.clamp(0.5 / n as f64, 1.0 - 0.5 / n as f64);
            // f32 interpolation of u D and D: ~1e-5; allow 2e-4 (an affine, not perspective-correct,
            // interpolation is off by up to ~0.2 here).
            assert!((l.colour[0][i] as f64 - expect).abs() < 2e-4, "row {py}: {} vs {expect}", l.colour[0][i]);
            checked += 1;
        }
    }
    assert!(checked > 20, "{checked} rows checked");
}

fn sample_layers(optics: &Optics, mode: SlabMode) -> (Camera, Vec<LayerPlanes>, LayerPlanes) {
    let mesh = gltf_in::from_bytes(&sample::glb(), Path::new("sample.glb"), &|_| unreachable!()).unwrap();
    let pose = mesh.camera.unwrap();
    let cam = Camera::from_optics(optics, pose).unwrap();
    let layers = render_mesh(&mesh, &cam, &Slabs::new(cam.diopters.clone(), mode), &hidden());
    let single = cam.single_layer(0);
    let plain = render_mesh(&mesh, &single, &Slabs::new(single.diopters.clone(), SlabMode::Hard), &hidden()).remove(0);
    (cam, layers, plain)
}

#[test]
fn sample_glb_reads_back_as_the_generated_mesh() {
    let read = gltf_in::from_bytes(&sample::glb(), Path::new("sample.glb"), &|_| unreachable!()).unwrap();
    let want = sample::mesh();
    assert_eq!(read.triangles.len(), want.triangles.len());
    assert_eq!(read.camera, Some(Pose::default()));
    for (a, b) in read.positions.iter().zip(&want.positions) {
        // Stored as f32: relative 6e-8 of coordinates below 4 m.
        assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6), "{a:?} {b:?}");
    }
    // The checker comes back through an 8-bit sRGB PNG: within half a code, ~0.5 / 255 in sRGB.
    let (t, u) = (&read.textures[0], &want.textures[0]);
    assert_eq!((t.width, t.height), (u.width, u.height));
    assert!(t.texels.iter().zip(&u.texels).all(|(a, b)| (0..3).all(|k| (a[k] - b[k]).abs() < 4e-3)));
}

#[test]
fn composited_sample_mpi_matches_a_plain_z_buffer_render() {
    let optics = quarter_optics();
    for mode in [SlabMode::Hard, SlabMode::Linear] {
        let (cam, layers, plain) = sample_layers(&optics, mode);
        assert!(nonempty(&layers).len() >= 8, "{mode:?}: {:?}", nonempty(&layers));
        let mpi = planes_to_mpi(layers, cam.width, cam.height, cam.diopters.clone()).unwrap();
        // Through the files: 16-bit sRGB PNGs, the layers' colour quantisation.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("mpi");
        crate::io::mpi_dir::save_mpi(&path, &mpi, &Default::default()).unwrap();
        let back = crate::io::mpi_dir::load_mpi(&path).unwrap();
        let p = psnr(&composite::composite_mpi(&back), &over_black(&plain));
        // The issue's bar: 40 dB. The alpha rule makes the composite equal to the 16-sample z-buffer
        // up to f32 rounding and 16-bit quantisation (~1e-5): far above it.
        assert!(p >= 40.0, "{mode:?}: PSNR {p:.2} dB");
        eprintln!("sample scene, {mode:?}: composited MPI vs plain z-buffer: {p:.2} dB");
    }
}

#[test]
fn the_hidden_sphere_is_in_its_own_layer() {
    let optics = quarter_optics();
    let (cam, layers, _) = sample_layers(&optics, SlabMode::Hard);
    let c = sample::HIDDEN_CENTRE;
    let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Hard);
    let layer = slabs.shares(1.0 / -c[2]).0[0].layer;
    assert_eq!(layer, 4, "1 / 0.8 m = 1.25 D: the 1.2 D layer");
    let (u, v, _) = cam.project(c, layer).unwrap();
    let r_px = sample::HIDDEN_RADIUS / -c[2] * cam.focal_px[layer];
    let centre_view = composite_planes(&layers);
    let mut red = 0;
    for py in 0..cam.height {
        for px in 0..cam.width {
            let (dx, dy) = (px as f64 + 0.5 - u, py as f64 + 0.5 - v);
            if dx * dx + dy * dy > (0.7 * r_px).powi(2) {
                continue;
            }
            let i = py * cam.width + px;
            // In its layer: opaque red (base colour 0.9, 0.1, 0.1, unlit).
            assert_eq!(layers[layer].alpha[i], 1.0);
            assert!((layers[layer].colour[0][i] - 0.9).abs() < 1e-6 && layers[layer].colour[1][i] < 0.11);
            // In the centre view: the occluder's green.
            assert!((centre_view[1][i] - 0.6).abs() < 1e-5 && centre_view[0][i] < 0.21, "{px} {py}");
            red += 1;
        }
    }
    // r = 0.018 / 0.8 x 668 px = 15 px: at least a few hundred pixels inside 0.7 r.
    assert!(red > 200, "{red}");
}

#[test]
fn one_gaussian_has_the_projected_second_moments() {
    let cam = Camera::simple(Pose::default(), 128, 128, 400.0, vec![0.0, 1.0, 2.0]);
    let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Hard);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let q = [0.9f32, 0.2, -0.3, 0.25];
    let qn = q.iter().map(|v| v * v).sum::<f32>().sqrt();
    let s = ply::Splats {
        position: vec![[0.012, -0.006, -1.0]],
        opacity: vec![0.5],
        scale: vec![[0.02, 0.01, 0.015]],
        rotation: vec![q.map(|v| v / qn)],
        degree: 0,
        sh: vec![[h, h, h]],
    };
    let layers = splat::render_splats(&s, &cam, &slabs, &hidden());
    assert_eq!(nonempty(&layers), vec![1]);
    let a = &layers[1].alpha;
    let (mut m0, mut mx, mut my) = (0.0, 0.0, 0.0);
    for py in 0..128 {
        for px in 0..128 {
            let w = a[py * 128 + px] as f64;
            m0 += w;
            mx += w * (px as f64 + 0.5);
            my += w * (py as f64 + 0.5);
        }
    }
    let (mx, my) = (mx / m0, my / m0);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for py in 0..128 {
        for px in 0..128 {
            let w = a[py * 128 + px] as f64;
            let (dx, dy) = (px as f64 + 0.5 - mx, py as f64 + 0.5 - my);
            sxx += w * dx * dx;
            sxy += w * dx * dy;
            syy += w * dy * dy;
        }
    }
    let got = [sxx / m0, sxy / m0, syy / m0];
    // Independent reference: Sigma' = J Sigma_c J^T + 0.3 I with J from finite differences of the camera's
    // own projection (not the analytic Jacobian the splatter uses), Sigma_c = R S^2 R^T from the quaternion.
    let [w, x, y, z] = s.rotation[0].map(f64::from);
    let r = [
        [w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z],
    ];
    let sc = s.scale[0].map(f64::from);
    let sigma = |i: usize, j: usize| (0..3).map(|k| r[i][k] * sc[k] * sc[k] * r[j][k]).sum::<f64>();
    let m = s.position[0].map(f64::from);
    let eps = 1e-6;
    let mut jac = [[0.0; 3]; 2];
    for k in 0..3 {
        let (mut p, mut q) = (m, m);
        p[k] += eps;
        q[k] -= eps;
        let (a, b) = (cam.project(p, 1).unwrap(), cam.project(q, 1).unwrap());
        jac[0][k] = (a.0 - b.0) / (2.0 * eps);
        jac[1][k] = (a.1 - b.1) / (2.0 * eps);
    }
    let proj = |a: usize, b: usize| {
        (0..3).map(|i| (0..3).map(|j| jac[a][i] * sigma(i, j) * jac[b][j]).sum::<f64>()).sum::<f64>()
    };
    let want = [proj(0, 0) + 0.3, proj(0, 1), proj(1, 1) + 0.3];
    // The footprint is cut at r^2 = 9 (3 sigma, as 3DGS does; opacity 0.5 keeps the 1/255 cut at
    // r^2 = 2 ln 127.5 = 9.7 outside it). For a 2-D Gaussian r^2 is exponential with mean 2, so the
    // truncated second moment is Sigma' E[r^2 | r^2 <= 9] / 2 = Sigma' (1 - 4.5 e^-4.5 / (1 - e^-4.5)).
    let k = 1.0 - 4.5 * (-4.5f64).exp() / (1.0 - (-4.5f64).exp());
    let scale = want[0].max(want[2]);
    for (g, w) in got.iter().zip(want) {
        let rel = (g - k * w).abs() / scale;
        // 1 % (the issue's bar), of the largest variance: sampling a ~8 px Gaussian at pixel centres
        // moves its moments by far less (the discrete sum is a midpoint rule of a smooth integrand).
        assert!(rel < 0.01, "moments {got:?} vs {:?}: {rel}", want.map(|v| k * v));
        eprintln!("one Gaussian: moment {g:.4} vs predicted {:.4} ({:.3} %)", k * w, 100.0 * rel);
    }
    let (u, v, _) = cam.project(m, 1).unwrap();
    assert!((mx - u).abs() < 0.01 && (my - v).abs() < 0.01, "centre {mx} {my} vs {u} {v}");
}

#[test]
fn sample_splats_composite_like_an_unsliced_render() {
    let optics = quarter_optics();
    let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
    let s = ply::parse(&ply::encode(&sample::splats(0.004)), Path::new("sample_splats.ply")).unwrap();
    assert!(s.len() > 10_000, "{}", s.len());
    for mode in [SlabMode::Hard, SlabMode::Linear] {
        let layers = splat::render_splats(&s, &cam, &Slabs::new(cam.diopters.clone(), mode), &hidden());
        assert!(nonempty(&layers).len() >= 8);
        let single = cam.single_layer(0);
        let plain = splat::render_splats(&s, &single, &Slabs::new(single.diopters.clone(), SlabMode::Hard), &hidden())
            .remove(0);
        let p = psnr(&composite_planes(&layers), &over_black(&plain));
        // The bar is 35 dB. Over-compositing is associative, so slicing only changes where each layer's
        // T < 1e-4 early stop cuts and (linear) the opacity split of overlapping splats.
        assert!(p >= 35.0, "{mode:?}: {p:.2} dB");
        eprintln!("sample splats, {mode:?}: composited MPI vs unsliced render: {p:.2} dB");
    }
}

#[test]
fn sh_degree_one_changes_colour_with_direction() {
    // f_rest of degree 1: basis -C1 y, C1 z, -C1 x. Along -Z (looking ahead), only the z term counts.
    let mut sh = vec![[0.0f32; 3]; 4];
    sh[2] = [1.0, 0.0, 0.0];
    let c = splat::sh_colour(&sh, 1, [0.0, 0.0, -1.0]);
    assert!((c[0] - (0.5 - 0.488_602_52)).abs() < 1e-6 && (c[1] - 0.5).abs() < 1e-6);
}

fn ply_header(format: &str, n: u64, props: &[&str]) -> Vec<u8> {
    let mut h = format!("ply\nformat {format} 1.0\nelement vertex {n}\n");
    for p in props {
        h.push_str(&format!("property float {p}\n"));
    }
    h.push_str("end_header\n");
    h.into_bytes()
}

const PROPS: [&str; 14] = [
    "x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2",
    "rot_3",
];

#[test]
fn ply_reads_ascii_and_binary_and_activates() {
    let mut ascii = ply_header("ascii", 2, &PROPS);
    ascii.extend_from_slice(b"0 0 -1 0 0 0 0 -3 -3 -3 1 0 0 0\n1 2 -3 0.5 0.5 0.5 2 0 0 0 0 0 0 2\n");
    let s = ply::parse(&ascii, Path::new("a.ply")).unwrap();
    assert_eq!(s.len(), 2);
    assert!((s.opacity[0] - 0.5).abs() < 1e-7);
    assert!((s.scale[0][0] - (-3.0f32).exp()).abs() < 1e-7);
    assert_eq!(s.rotation[1], [0.0, 0.0, 0.0, 1.0]);
    let again = ply::parse(&ply::encode(&s), Path::new("b.ply")).unwrap();
    assert_eq!(again.len(), 2);
    assert!((again.opacity[1] - s.opacity[1]).abs() < 1e-6);
    assert!((again.scale[0][1] - s.scale[0][1]).abs() < 1e-7);
}

#[test]
fn ply_refuses_malformed_files_with_clear_errors() {
    let check = |bytes: &[u8], needle: &str| {
        let e = ply::parse(bytes, Path::new("bad.ply")).unwrap_err().to_string();
        assert!(e.starts_with("bad.ply: ") && e.contains(needle), "{e}");
    };
    // 10^9 vertices in a few hundred bytes: refused before anything is allocated.
    let mut huge = ply_header("binary_little_endian", 1_000_000_000, &PROPS);
    huge.extend_from_slice(&[0u8; 56]);
    check(&huge, "declares 1000000000 vertices");
    check(&ply_header("ascii", 1_000_000_000, &PROPS), "more than");
    check(b"plx\n", "PLY header");
    check(&ply_header("binary_big_endian", 1, &PROPS), "binary_little_endian or ascii");
    check(&ply_header("ascii", 1, &PROPS[..13]), "rot_3");
    let mut rest = PROPS.to_vec();
    rest.push("f_rest_0");
    check(&ply_header("ascii", 1, &rest), "1 f_rest_* properties");
    let mut trunc = ply_header("ascii", 2, &PROPS);
    trunc.extend_from_slice(b"0 0 -1 0 0 0 0 -3 -3 -3 1 0 0 0 0 0 -1 0 0 0 0 -3 -3 -3 1 0\n");
    check(&trunc, "ends inside vertex 1");
    let mut nan = ply_header("ascii", 1, &PROPS);
    nan.extend_from_slice(b"nan 0 -1 0 0 0 0 -3 -3 -3 1 0 0 0\n");
    check(&nan, "not finite");
    let mut zero_q = ply_header("ascii", 1, &PROPS);
    zero_q.extend_from_slice(b"0 0 -1 0 0 0 0 -3 -3 -3 0 0 0 0\n");
    check(&zero_q, "quaternion");
    let mut list = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar int idx\nend_header\n".to_vec();
    list.push(b'0');
    check(&list, "list properties");
}

#[test]
fn gltf_refuses_malformed_files_with_clear_errors() {
    let none: &dyn Fn(&str) -> Result<Vec<u8>, RenderError> = &|n| Err(RenderError::input(Path::new(n), "not here"));
    let e = |b: &[u8]| gltf_in::from_bytes(b, Path::new("bad.glb"), none).unwrap_err().to_string();
    assert!(e(b"not json").contains("bad.glb: not a valid glTF"));
    assert!(e(br#"{"asset":{"version":"2.0"}}"#).contains("no scene"));
    // A buffer shorter than its declared length.
    let short = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":100,"uri":"data:application/octet-stream;base64,AAAA"}],"scenes":[{"nodes":[]}]}"#;
    assert!(e(short).contains("declared byteLength is 100"), "{}", e(short));
    // An external buffer that is not beside the file.
    let outside =
        br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"../secret.bin"}],"scenes":[{"nodes":[]}]}"#;
    assert!(e(outside).contains("plain relative file name"), "{}", e(outside));
    // A truncated GLB.
    let glb = sample::glb();
    assert!(e(&glb[..glb.len() / 2]).contains("not a valid glTF"));
    // An index past the vertices (accessor valid, data hostile): patch the first index buffer's values.
    let mut bytes = sample::glb();
    let view_pos = bytes.windows(4).rposition(|w| w == b"BIN\0").unwrap() + 4;
    // Floor: 4 positions (48 B) + 4 uvs (32 B), then indices: set the first to 77.
    bytes[view_pos + 80..view_pos + 84].copy_from_slice(&77u32.to_le_bytes());
    assert!(e(&bytes).contains("past the primitive's 4 vertices"), "{}", e(&bytes));
}

#[test]
fn obj_reads_faces_materials_and_refuses_bad_ones() {
    let mtl = b"newmtl red\nKd 0.9 0.1 0.1\n".to_vec();
    let resolve = move |name: &str| -> Result<Vec<u8>, RenderError> {
        if name == "m.mtl" {
            Ok(mtl.clone())
        } else {
            Err(RenderError::input(Path::new(name), "cannot read: not found"))
        }
    };
    let obj = b"mtllib m.mtl\nv 0 0 -1\nv 1 0 -1\nv 1 1 -1\nv 0 1 -1\nusemtl red\nf 1 2 3 4\n";
    let m = obj::from_bytes(obj, Path::new("q.obj"), &resolve).unwrap();
    assert_eq!(m.triangles.len(), 2);
    assert_eq!(m.materials[m.tri_material[0] as usize].colour, [0.9, 0.1, 0.1]);
    let e = obj::from_bytes(b"v 0 0 0\nv 1 0 0\nf 1 2 9\n", Path::new("bad.obj"), &resolve).unwrap_err().to_string();
    assert!(e.starts_with("bad.obj: "), "{e}");
    let e = obj::from_bytes(b"v 0 0 0\n", Path::new("empty.obj"), &resolve).unwrap_err().to_string();
    assert!(e.contains("no faces"), "{e}");
    let e = obj::from_bytes(b"mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", Path::new("x.obj"), &resolve)
        .unwrap_err()
        .to_string();
    assert!(e.contains("gone.mtl"), "{e}");
    let e = obj::from_bytes(b"v 0 0 zz\nf 1 2 3\n", Path::new("nan.obj"), &resolve).unwrap_err().to_string();
    assert!(e.starts_with("nan.obj: "), "{e}");
}

#[test]
fn rgbd_pixels_go_to_their_layers_with_nothing_behind() {
    let optics = tiny_optics();
    let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
    let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Hard);
    let (w, h) = (cam.width, cam.height);
    // Left half at 2 m (0.5 D: layer 2 at 0.6 D), right half at 0.25 m (4 D: layer 13 at 3.9 D), one hole.
    let mut img = rgbd::Rgbd {
        width: w,
        height: h,
        colour: vec![[0.5, 0.25, 0.125]; w * h],
        depth: (0..w * h).map(|i| if i % w < w / 2 { 2.0 } else { 0.25 }).collect(),
    };
    img.depth[10 * w + 10] = 0.0;
    let intr = rgbd::Intrinsics::from_camera(&cam, w, h);
    let layers = rgbd::render_rgbd(&img, intr, &cam, &slabs, 0);
    assert_eq!(nonempty(&layers), vec![2, 13]);
    assert_eq!(layers[2].alpha[5 * w + 3], 1.0);
    assert_eq!(layers[2].alpha[10 * w + 10], 0.0, "no data, no content");
    assert_eq!(layers[2].alpha[5 * w + w - 3], 0.0, "nothing behind the foreground");
    // Dilation: the background is copied 3 pixels in under the near half, into the far layer.
    let dil = rgbd::render_rgbd(&img, intr, &cam, &slabs, 3);
    let row = 5 * w;
    assert!((w / 2..w / 2 + 3).all(|x| dil[2].alpha[row + x] == 1.0));
    assert_eq!(dil[2].alpha[row + w / 2 + 3], 0.0);
    assert_eq!(dil[13].alpha, layers[13].alpha, "the foreground is unchanged");
}

/// Mutated and truncated versions of valid files through every reader: an error or a value, never a
/// panic (a cheap stand-in for the fuzz targets in `fuzz/`, run in every `cargo test`).
#[test]
fn readers_survive_mutated_files() {
    let mut rng = crate::rng::SplitMix64::new(14);
    let small_ply = {
        let s = sample::splats(0.02);
        let mut s2 = ply::Splats { degree: 0, ..ply::Splats::default() };
        for i in 0..s.len().min(40) {
            s2.position.push(s.position[i]);
            s2.opacity.push(s.opacity[i]);
            s2.scale.push(s.scale[i]);
            s2.rotation.push(s.rotation[i]);
            s2.sh.push(s.sh[i]);
        }
        ply::encode(&s2)
    };
    let obj_text = b"mtllib m.mtl\nv 0 0 -1\nv 1 0 -1\nv 1 1 -1\nv 0 1 -1\nvt 0 0\nvt 1 1\nusemtl a\nf 1/1 2/2 3/1 4/2\nf -1 -2 -3\n".to_vec();
    let none: &dyn Fn(&str) -> Result<Vec<u8>, RenderError> = &|n| Err(RenderError::input(Path::new(n), "absent"));
    let inputs: [(&str, Vec<u8>); 3] = [("glb", sample::glb()), ("ply", small_ply), ("obj", obj_text)];
    for (kind, good) in inputs {
        for round in 0..300 {
            let mut b = good.clone();
            let flips = 1 + (rng.next_u64() % 8) as usize;
            for _ in 0..flips {
                let at = (rng.next_u64() % b.len() as u64) as usize;
                b[at] = rng.next_u64() as u8;
            }
            if round % 3 == 0 {
                let keep = (rng.next_u64() % b.len() as u64) as usize;
                b.truncate(keep);
            }
            let path = Path::new("mutated");
            match kind {
                "glb" => drop(gltf_in::from_bytes(&b, path, none)),
                "ply" => drop(ply::parse(&b, path)),
                _ => drop(obj::from_bytes(&b, path, none)),
            }
        }
    }
}

#[test]
fn a_glb_whose_header_length_is_below_the_header_is_refused_not_a_panic() {
    // The gltf_mpi fuzz target's finding (fuzz/regressions/gltf_mpi): header length 0.
    let bytes = [0x67, 0x6c, 0x54, 0x46, 0xcb, 0x2d, 0, 0, 0, 0, 0, 0, 0, 0, 0xfe, 0xff, 0xca, 0xc8];
    let refuse = |_: &str| -> Result<Vec<u8>, RenderError> { Err(RenderError::input(Path::new("x"), "no files")) };
    let e = super::gltf_in::from_bytes(&bytes, Path::new("f.glb"), &refuse).unwrap_err().to_string();
    assert!(e.contains("f.glb") && e.contains("its header says 0 bytes"), "{e}");
}

#[test]
fn an_mtl_colour_with_fewer_than_three_values_is_refused_not_a_panic() {
    // The obj_mesh fuzz target's finding (fuzz/regressions/obj_mesh): `Kd` with one value.
    let obj = b"mtllib m.mtl\nusemtl a\nv 0 0 -1\nv 1 0 -1\nv 0 1 -1\nf 1 2 3\n";
    let mtl = |_: &str| -> Result<Vec<u8>, RenderError> { Ok(b"newmtl a\nKd 0.5\n".to_vec()) };
    let e = super::obj::from_bytes(obj, Path::new("f.obj"), &mtl).unwrap_err().to_string();
    assert!(e.contains("m.mtl") && e.contains("Kd needs three numbers"), "{e}");
}
