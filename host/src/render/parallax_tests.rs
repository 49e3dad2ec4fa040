//! Parallax through the hologram: a surface hidden in the centre view behind a nearer one is present in its
//! own layer, and in the simulated left and right pupil views of the hologram it shows on the side, and by
//! the amount, that ray geometry predicts.
//!
//! The scene: a red square (half-width [`A_PX`]) on a far layer, exactly behind a green square (half-width
//! [`B_PX`]) on a near layer, both centred, on a black (transparent) background. Only the red hologram is
//! computed: the green square emits no red and is opaque, so in red it is a pure occluder.
//!
//! The prediction (independent of the wave optics): the telecentric eyepiece sends the pupil point `x_p` the
//! plane wave of direction `tan(theta) = x_p / f`, so what a layer at distance `z_L` from the SLM shows is seen
//! at the focus plane `z` displaced by `(z - z_L) x_p / f`. With the views focused on the near layer, the far
//! square moves by `s(x_p) = (z_near - z_far) x_p / (f p)` pixels while the occluder stays put; averaging
//! that over the pupil's disc and masking with the occluder gives the red each view should show.

use rph_core::optics::{Colour, Optics, OpticsParams};

use super::camera::{Camera, Pose};
use super::mesh::TriMesh;
use super::planes_to_mpi;
use super::raster::render_mesh;
use super::slab::{SlabMode, Slabs};
use super::tests::{hidden, rect_mesh};
use crate::engine::{EngineOptions, core_holograms};
use crate::grid::Plane;
use crate::holo::Levels;
use crate::reference::asm::{AsmOptions, AsmPropagator};
use crate::reference::viewer::{Pupil, pupil_view};

/// The far layer (0.6 D, 1.67 m) and the near one (5.4 D, 0.185 m): 4.0 mm apart behind the eyepiece.
const FAR: usize = 2;
const NEAR: usize = 18;
/// Half-widths, pixels, of the hidden red square and of the green occluder in front of it.
const A_PX: f64 = 20.0;
const B_PX: f64 = 23.0;
/// Pupils: radius 0.15 mm at x = -0.5, 0, +0.5 mm. The red band spans +-lambda f / 2p = +-0.88 mm of pupil, so
/// the side pupils (0.35 to 0.65 mm) lie inside it; the shift at their centres is 6.4 px.
const PUPIL_RADIUS_M: f64 = 0.15e-3;
const PUPIL_OFFSET_M: f64 = 0.5e-3;
/// A right pupil nearer the centre (shift 4.5 px).
const NEARER_M: f64 = 0.35e-3;
/// Phase frames averaged by the eye (more frames: less speckle in the views).
const FRAMES: u32 = 12;
/// Rows and columns measured: the squares' rows with a margin, and columns within this many pixels of the
/// centre (the floor is taken from the columns beyond).
const ROW_MARGIN: usize = 8;
const WINDOW_PX: f64 = 60.0;

/// The display's pixels and layers, cropped to 512 x 192: the same pitch, hence the same shifts in pixels. Wide
/// enough that the light the side pupils take from the square (at 17 mrad, 1.6 mm sideways over the 95 mm hop)
/// still meets the SLM: at 256 x 128 the SLM's edge cut it and the side views saw the square 6 x dimmer.
fn optics() -> Optics {
    OpticsParams { width: 512, height: 192, ..OpticsParams::default() }.validate().unwrap()
}

fn append(mesh: &mut TriMesh, other: &TriMesh) {
    for (t, &m) in other.triangles.iter().zip(&other.tri_material) {
        let mat = mesh.add_material(other.materials[m as usize].clone());
        let p = t.map(|i| other.positions[i as usize]);
        mesh.push_triangle(p, [[0.0; 2]; 3], mat);
    }
}

/// Per-view numbers: the red left and right of the occluder's centre, and the centroid of all of it.
#[derive(Debug)]
struct Red {
    left: f64,
    right: f64,
    centroid_px: f64,
}

/// Red light per column over the measured rows, `column_mass[c]`, reduced to side masses and a centroid
/// relative to the centre `cx`.
fn sides(column_mass: &[f64], cx: f64) -> Red {
    let (mut left, mut right, mut moment) = (0.0, 0.0, 0.0);
    for (c, &m) in column_mass.iter().enumerate() {
        let x = c as f64 + 0.5 - cx;
        if x.abs() >= WINDOW_PX {
            continue;
        }
        if x < 0.0 {
            left += m
        } else {
            right += m
        }
        moment += m * x;
    }
    Red { left, right, centroid_px: moment / (left + right) }
}

/// The view's red per column over the measured rows, less the floor (the mean of the columns outside the
/// window: amplitude-discard noise, no scene there).
fn measured(view: &Plane, cx: f64, cy: f64) -> Red {
    let (w, h) = view.shape();
    let rows = (cy - A_PX) as usize - ROW_MARGIN..((cy + A_PX) as usize + ROW_MARGIN).min(h);
    let mass: Vec<f64> = (0..w).map(|c| rows.clone().map(|r| view.data()[r * w + c]).sum()).collect();
    let outside: Vec<f64> = (0..w).filter(|&c| (c as f64 + 0.5 - cx).abs() >= WINDOW_PX).map(|c| mass[c]).collect();
    let floor = outside.iter().sum::<f64>() / outside.len() as f64;
    sides(&mass.iter().map(|m| m - floor).collect::<Vec<_>>(), cx)
}

/// Ray geometry: the fraction of the pupil's disc through which pixel (i, j) sees the far square, shifted
/// by `shift_per_m` pixels per metre of pupil, where the occluder does not cover it.
fn predicted(w: usize, h: usize, cx: f64, cy: f64, pupil_x_m: f64, shift_per_m: f64) -> Red {
    const N: i32 = 40;
    let mut samples = Vec::new();
    for a in -N..=N {
        for b in -N..=N {
            let (u, v) = (a as f64 / N as f64, b as f64 / N as f64);
            if u * u + v * v <= 1.0 {
                samples.push((pupil_x_m + u * PUPIL_RADIUS_M, v * PUPIL_RADIUS_M));
            }
        }
    }
    let mut mass = vec![0.0; w];
    for j in 0..h {
        for (i, m) in mass.iter_mut().enumerate() {
            let (x, y) = (i as f64 + 0.5 - cx, j as f64 + 0.5 - cy);
            if x.abs() < B_PX && y.abs() < B_PX {
                continue;
            }
            let seen = samples
                .iter()
                .filter(|(px, py)| (x - px * shift_per_m).abs() < A_PX && (y - py * shift_per_m).abs() < A_PX)
                .count();
            *m += seen as f64 / samples.len() as f64;
        }
    }
    sides(&mass, cx)
}

#[test]
fn the_hidden_square_shows_in_the_pupil_views_where_the_geometry_predicts() {
    let optics = optics();
    let cam = Camera::from_optics(&optics, Pose::default()).unwrap();
    let (cx, cy) = (cam.cx, cam.cy);
    let (far, near) = (optics.layer(FAR as u32).unwrap(), optics.layer(NEAR as u32).unwrap());
    let mut mesh = rect_mesh(&cam, 1.0 / far.diopter, (cx - A_PX, cx + A_PX), (cy - A_PX, cy + A_PX), [0.9, 0.0, 0.0]);
    let occluder = rect_mesh(&cam, 1.0 / near.diopter, (cx - B_PX, cx + B_PX), (cy - B_PX, cy + B_PX), [0.0, 0.8, 0.0]);
    append(&mut mesh, &occluder);
    let layers = render_mesh(&mesh, &cam, &Slabs::new(cam.diopters.clone(), SlabMode::Hard), &hidden());

    // Present in its own layer, behind the occluder, which hides it completely from the centre of the eye.
    let centre = (cy as usize) * cam.width + cx as usize;
    // Colours within f32 rounding of the materials' (the rasteriser interpolates them).
    assert_eq!((layers[FAR].alpha[centre], layers[NEAR].alpha[centre]), (1.0, 1.0));
    assert!((layers[FAR].colour[0][centre] - 0.9).abs() < 1e-6 && layers[NEAR].colour[0][centre].abs() < 1e-6);
    let occupied: Vec<usize> = (0..layers.len()).filter(|&l| layers[l].alpha.iter().any(|&a| a > 0.0)).collect();
    assert_eq!(occupied, vec![FAR, NEAR]);

    let options = EngineOptions::new(vec![Colour::Red], FRAMES, 11, Levels::Continuous);
    let hologram = |layers| {
        let mpi = planes_to_mpi(layers, cam.width, cam.height, cam.diopters.clone()).unwrap();
        core_holograms(&mpi, &optics, &options, &hidden()).unwrap().0
    };
    let set = hologram(layers);
    let frames = set.phases(Colour::Red).unwrap();
    let alone_mesh =
        rect_mesh(&cam, 1.0 / far.diopter, (cx - A_PX, cx + A_PX), (cy - A_PX, cy + A_PX), [0.9, 0.0, 0.0]);
    let alone = hologram(render_mesh(&alone_mesh, &cam, &Slabs::new(cam.diopters.clone(), SlabMode::Hard), &hidden()));
    let alone_frames = alone.phases(Colour::Red).unwrap();

    let focal = optics.focal_length().unwrap();
    let shift_per_m = (near.distance_m - far.distance_m) / (focal * optics.pitch());
    let prop = AsmPropagator::new();
    let view_of = |frames: &[Plane], x: f64| {
        let pupil = Pupil { centre_x_m: x, centre_y_m: 0.0, radius_m: PUPIL_RADIUS_M };
        pupil_view(&prop, frames, &optics, Colour::Red, near.distance_m, &pupil, &AsmOptions::default()).unwrap()
    };
    let view = |x: f64| view_of(frames, x);
    // The far square's brightness through each pupil, seen alone (no occluder): the unit that turns red light
    // into "pixels of the square seen", comparable with the geometry's count.
    let unit = |x: f64| {
        let v = view_of(alone_frames, x);
        let (w, h) = v.shape();
        let inside = |i: usize, j: usize| {
            let (dx, dy) = (i as f64 + 0.5 - cx - x * shift_per_m, j as f64 + 0.5 - cy);
            dx.abs() < A_PX - 6.0 && dy.abs() < A_PX - 6.0
        };
        let values: Vec<f64> = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .filter(|&(i, j)| inside(i, j))
            .map(|(i, j)| v.data()[j * w + i])
            .collect();
        values.iter().sum::<f64>() / values.len() as f64
    };
    let (w, h) = (cam.width, cam.height);
    let mut seen = Vec::new();
    for (name, x) in
        [("left", -PUPIL_OFFSET_M), ("centre", 0.0), ("right", PUPIL_OFFSET_M), ("right, nearer", NEARER_M)]
    {
        let v = view(x);
        let got = measured(&v, cx, cy);
        let want = predicted(w, h, cx, cy, x, shift_per_m);
        let u = unit(x);
        println!(
            "{name} pupil ({:+.2} mm): far square shifted {:+.2} px; red left / right of the occluder {:.0} / {:.0}, \
             {:.0} / {:.0} pixels of the square (geometry {:.1} / {:.1}); centroid {:+.2} px (geometry {:+.2})",
            x * 1e3,
            x * shift_per_m,
            got.left,
            got.right,
            got.left / u,
            got.right / u,
            want.left,
            want.right,
            got.centroid_px,
            if want.left + want.right > 0.0 { want.centroid_px } else { 0.0 },
        );
        seen.push((got, want, x * shift_per_m));
    }
    let [(left, want_left, s_left), (centre, want_centre, _), (right, want_right, s_right), (nearer, _, s_nearer)] =
        &seen[..]
    else {
        unreachable!()
    };
    // Ray geometry: the centre pupil sees nothing of the square (the disc's shifts, at most 1.9 px, stay
    // inside the 3 px margin); each side pupil sees a sliver on its own side only.
    assert_eq!((want_centre.left, want_centre.right), (0.0, 0.0));
    assert!(want_left.right == 0.0 && want_left.left > 0.0 && want_right.left == 0.0 && want_right.right > 0.0);
    // The wave optics adds what rays cannot: light spread from the far layer meets the occluder's sharp edges
    // and is diffracted into every pupil, so the centre view shows both edges glowing (about 700 pixels of the
    // square's brightness each, docs/RENDER.md). By symmetry, alike: within 5 % (speckle of 12 frames over
    // ~400 pixels a side: a few per cent), centroid within 1/2 px of the middle.
    assert!((centre.left - centre.right).abs() < 0.05 * (centre.left + centre.right), "{centre:?}");
    assert!(centre.centroid_px.abs() < 0.5, "{centre:?}");
    // The parallax: a side pupil sees the hidden square's side at least 1.5 x brighter than the centre view
    // does and the other side at most half as bright, the two side views mirror each other (5 %, speckle) ...
    for (revealed, other, centre_side) in
        [(left.left, left.right, centre.left), (right.right, right.left, centre.right)]
    {
        assert!(revealed > 1.5 * centre_side && other < 0.5 * centre_side, "{revealed} {other} {centre_side}");
    }
    assert!((left.left - right.right).abs() < 0.05 * (left.left + right.right), "{left:?} {right:?}");
    // ... where the geometry lets it through: between the occluder's edge and the shifted square's far edge
    // (widened by the disc's 1.9 px), give or take the view's resolution lambda f / (2 r p) = 5.9 px ...
    let blur_px = PUPIL_RADIUS_M * shift_per_m;
    let resolution_px = optics.wavelength(Colour::Red) * focal / (2.0 * PUPIL_RADIUS_M * optics.pitch());
    for (red, s) in [(-left.centroid_px, -s_left), (right.centroid_px, *s_right), (nearer.centroid_px, *s_nearer)] {
        let (lo, hi) = (B_PX - resolution_px, A_PX + s + blur_px + resolution_px);
        assert!(red > lo && red < hi, "centroid {red} px outside ({lo}, {hi})");
    }
    // ... and more of it, further out, the further the pupil moves (the geometry's sliver widens with the shift).
    assert!(*s_nearer < *s_right);
    assert!(nearer.right < right.right && nearer.centroid_px < right.centroid_px, "{nearer:?} {right:?}");
}
