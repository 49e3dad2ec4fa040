//! `rph render`: meshes, Gaussian splats and RGB-D images into an MPI directory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};

use super::progress::Progress;
use super::{ConfigOpt, OutputOpt};
use crate::io::atomic::{self, Existing};
use crate::io::image::Depth;
use crate::io::mpi_dir::{self, SaveOptions};
use crate::mpi::Mpi;
use crate::render::camera::{Camera, Pose, Vec3};
use crate::render::rgbd::Intrinsics;
use crate::render::slab::{SlabMode, Slabs};
use crate::render::{self, InputKind, gltf_in, obj, ply, raster, rgbd, sample, splat};

/// Arguments of `rph render`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RenderArgs {
    /// The scene: .gltf / .glb, .obj (its .mtl and PNG textures beside it), .ply (3D Gaussian splats), or a
    /// colour .png (with --depth).
    #[arg(value_name = "INPUT", required_unless_present = "write_sample")]
    pub input: Option<PathBuf>,
    /// Output MPI directory (layer_NN.png + mpi.toml, the format `rph holo` reads); refused if it exists
    /// and is not empty, unless --force.
    #[arg(long, value_name = "DIR", required_unless_present = "write_sample")]
    pub out: Option<PathBuf>,
    /// Eye position X,Y,Z in scene metres [default: the file's camera, else the origin].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub camera_eye: Option<Vec3>,
    /// Point looked at, X,Y,Z [default: straight ahead along -Z].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub camera_target: Option<Vec3>,
    /// Up direction, X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,1,0")]
    pub camera_up: Vec3,
    /// Fit the scene into the diopter range: without a camera (file or flags), the eye is placed on the
    /// +Z side of the scene's bounds looking at their centre so that they fill the view; then the scene is
    /// scaled about the eye (which leaves the centre view unchanged) so that its nearest point sits at the
    /// last (nearest) layer's distance, 1 / diopter_max.
    #[arg(long)]
    pub fit: bool,
    /// Multiply scene coordinates by S first (scene units are metres: 0.001 for millimetres).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub scale: f64,
    /// RGB-D depth map for a .png INPUT: 16-bit grey PNG in millimetres (0 = no data) or .npy in metres.
    /// RGB-D HAS NO HIDDEN CONTENT: what the foreground hides is empty in every layer, so the pupil views
    /// show dark fringes beside depth edges (see --dilate).
    #[arg(long, value_name = "FILE")]
    pub depth: Option<PathBuf>,
    /// RGB-D pinhole intrinsics FX,FY,CX,CY in the colour image's pixels [default: the display's field of
    /// view, principal point at the centre].
    #[arg(long, value_name = "FX,FY,CX,CY", value_parser = parse_intrinsics)]
    pub intrinsics: Option<Intrinsics>,
    /// RGB-D: copy the background's colour N pixels in under the foreground at depth edges (a 5 % depth
    /// step), into the background's layer: a guess at the hidden content, invisible in the centre view.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub dilate: usize,
    /// Slab assignment: hard (each surface point to the layer whose slab holds it; slab boundaries halfway
    /// between layers) or linear (split between the two nearest layers by diopter, against banding).
    #[arg(long, default_value = "hard", value_parser = ["hard", "linear"])]
    pub split: String,
    /// Write 8-bit PNG layers instead of 16-bit.
    #[arg(long)]
    pub eight_bit: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Write the project's sample scene (sample.glb and the same surfaces as Gaussian splats,
    /// sample_splats.ply) into DIR and exit.
    #[arg(long, value_name = "DIR")]
    pub write_sample: Option<PathBuf>,
    /// With --write-sample: also write the benchmark inputs, bench_mesh.glb (about 100 k triangles) and
    /// bench_splats.ply (1 M Gaussians of SH degree 3, 260 MB).
    #[arg(long, requires = "write_sample")]
    pub bench_inputs: bool,
    #[command(flatten)]
    pub config: ConfigOpt,
    #[command(flatten)]
    pub output: OutputOpt,
}

fn parse_list(s: &str, n: usize) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| format!("'{t}' is not a number")))
        .collect::<Result<_, _>>()?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        return Err(format!("expected {n} finite numbers separated by commas, got '{s}'"));
    }
    Ok(v)
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v = parse_list(s, 3)?;
    Ok([v[0], v[1], v[2]])
}

fn parse_intrinsics(s: &str) -> Result<Intrinsics, String> {
    let v = parse_list(s, 4)?;
    if v[0] <= 0.0 || v[1] <= 0.0 {
        return Err(format!("'{s}': focal lengths must be > 0 pixels"));
    }
    Ok(Intrinsics { fx: v[0], fy: v[1], cx: v[2], cy: v[3] })
}

/// Runs `rph render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let existing = if args.output.force { Existing::Replace } else { Existing::Refuse };
    if let Some(dir) = &args.write_sample {
        return write_sample(dir, existing, args.bench_inputs);
    }
    let (Some(input), Some(out)) = (&args.input, &args.out) else { bail!("INPUT and --out are required") };
    // Claimed before the render: a refusal comes at once, and nothing appears until it is whole.
    let dir = atomic::AtomicDir::create(out, existing).with_context(|| format!("--out {}", out.display()))?;
    let started = Instant::now();
    let config = args.config.config.as_deref();
    let optics = crate::config::load_optics(config)?;
    let progress = Progress::new(args.quiet);
    let mpi = render_input(input, args, &optics, &progress)?;
    let t = Instant::now();
    let options = SaveOptions {
        depth: if args.eight_bit { Depth::Eight } else { Depth::Sixteen },
        made_for: Some(crate::config::describe(config)),
        ..SaveOptions::default()
    };
    mpi_dir::write_mpi_into(&dir, &mpi, &options)?;
    dir.commit()?;
    let occupied = mpi.layers().iter().filter(|l| !l.is_empty()).count();
    progress.note(&format!(
        "wrote {} ({} x {}, {} layers, {} with content; PNGs in {:.2} s) in {:.2} s",
        out.display(),
        mpi.width(),
        mpi.height(),
        mpi.layer_count(),
        occupied,
        t.elapsed().as_secs_f64(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn write_sample(dir: &Path, existing: Existing, bench: bool) -> Result<()> {
    let tmp = atomic::AtomicDir::create(dir, existing).with_context(|| format!("--write-sample {}", dir.display()))?;
    atomic::write_file(&tmp.join("sample.glb"), &sample::glb())?;
    atomic::write_file(&tmp.join("sample_splats.ply"), &ply::encode(&sample::splats(0.004)))?;
    if bench {
        atomic::write_file(&tmp.join("bench_mesh.glb"), &sample::glb_of(sample::bench_objects()))?;
        atomic::write_file(&tmp.join("bench_splats.ply"), &ply::encode(&sample::bench_splats(1_000_000)))?;
    }
    let out = tmp.commit()?;
    say_err!("wrote {} (sample.glb, sample_splats.ply)", out.display());
    Ok(())
}

/// Reads and renders any input kind into an MPI on the optics' layers (also used by `rph demo --scene`).
pub fn render_input(
    input: &Path,
    args: &RenderArgs,
    optics: &rph_core::optics::Optics,
    progress: &Progress,
) -> Result<Mpi> {
    ensure!(args.scale.is_finite() && args.scale > 0.0, "--scale {}: expected a positive number", args.scale);
    let kind = InputKind::of(input).with_context(|| {
        format!(
            "{}: unknown input kind: expected .gltf, .glb, .obj, .ply (Gaussian splats) or .png (with --depth)",
            input.display()
        )
    })?;
    let mode = if args.split == "linear" { SlabMode::Linear } else { SlabMode::Hard };
    let diopters: Vec<f64> = optics.layers().map(|l| l.diopter).collect();
    let slabs = Slabs::new(diopters.clone(), mode);
    let flags_pose = if args.camera_eye.is_some() || args.camera_target.is_some() {
        let eye = args.camera_eye.unwrap_or([0.0; 3]);
        let target = args.camera_target.unwrap_or([eye[0], eye[1], eye[2] - 1.0]);
        Some(Pose::look_at(eye, target, args.camera_up).ok_or(render::camera::CameraError::Degenerate)?)
    } else {
        None
    };
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let layers = match kind {
        InputKind::Gltf | InputKind::Obj => {
            let t = Instant::now();
            let mut mesh = if kind == InputKind::Gltf { gltf_in::load(input)? } else { obj::load(input)? };
            let read_s = t.elapsed().as_secs_f64();
            mesh.scale(args.scale);
            let pose = flags_pose.or(mesh.camera).unwrap_or_default();
            let mut camera = Camera::from_optics(optics, pose)?;
            if args.fit {
                let explicit = flags_pose.is_some() || mesh.camera.is_some();
                let (pose, s) = fit(&mesh.positions, &camera, explicit, optics.params().diopter_max)
                    .with_context(|| format!("--fit {}", input.display()))?;
                camera.pose = pose;
                for p in &mut mesh.positions {
                    *p = [0, 1, 2].map(|k| pose.eye[k] + s * (p[k] - pose.eye[k]));
                }
            }
            progress.note(&format!("{}: {} triangles, read in {read_s:.3} s", input.display(), mesh.triangles.len()));
            timed(progress, "rasterising tile rows", "rasterised", |bar| {
                raster::render_mesh(&mesh, &camera, &slabs, bar)
            })
        }
        InputKind::Splats => {
            let t = Instant::now();
            let mut s = ply::load(input)?;
            let read_s = t.elapsed().as_secs_f64();
            for p in &mut s.position {
                *p = p.map(|v| (v as f64 * args.scale) as f32);
            }
            for sc in &mut s.scale {
                *sc = sc.map(|v| (v as f64 * args.scale) as f32);
            }
            let mut camera = Camera::from_optics(optics, flags_pose.unwrap_or_default())?;
            if args.fit {
                let pts: Vec<Vec3> = s.position.iter().map(|p| p.map(f64::from)).collect();
                let (pose, k) = fit(&pts, &camera, flags_pose.is_some(), optics.params().diopter_max)
                    .with_context(|| format!("--fit {}", input.display()))?;
                camera.pose = pose;
                for p in &mut s.position {
                    *p = [0, 1, 2].map(|i| (pose.eye[i] + k * (p[i] as f64 - pose.eye[i])) as f32);
                }
                for sc in &mut s.scale {
                    *sc = sc.map(|v| (v as f64 * k) as f32);
                }
            }
            progress.note(&format!(
                "{}: {} Gaussians, SH degree {}, read in {read_s:.3} s",
                input.display(),
                s.len(),
                s.degree
            ));
            timed(progress, "splatting tile rows", "splatted", |bar| splat::render_splats(&s, &camera, &slabs, bar))
        }
        InputKind::Rgbd => {
            let depth = args.depth.as_deref().with_context(|| {
                format!("{}: a colour PNG needs --depth FILE (16-bit PNG in mm, or .npy in metres)", input.display())
            })?;
            let img = rgbd::load(input, depth)?;
            let camera = Camera::from_optics(optics, Pose::default())?;
            let intr = args.intrinsics.unwrap_or_else(|| Intrinsics::from_camera(&camera, img.width, img.height));
            progress.note(&format!(
                "{}: {} x {} RGB-D (no hidden content: the layers are empty behind the foreground)",
                input.display(),
                img.width,
                img.height
            ));
            rgbd::render_rgbd(&img, intr, &camera, &slabs, args.dilate)
        }
    };
    Ok(render::planes_to_mpi(layers, w, h, diopters)?)
}

/// `--fit`: the pose (framing the bounds when no camera was given) and the scale about the eye that puts
/// the nearest point in front of the eye at 1 / diopter_max.
#[allow(clippy::needless_range_loop)]
fn fit(points: &[Vec3], camera: &Camera, explicit: bool, diopter_max: f64) -> Result<(Pose, f64)> {
    ensure!(diopter_max > 0.0, "the optics' diopter_max is 0: there is no range to fit into");
    ensure!(!points.is_empty(), "the scene is empty");
    let mut pose = camera.pose;
    if !explicit {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let c = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let r = 0.5 * render::camera::norm(render::camera::sub(hi, lo)).max(1e-9);
        let half = camera.half_fov().0.min(camera.half_fov().1);
        let dist = r / half.sin();
        pose = Pose::look_at([c[0], c[1], c[2] + dist], c, [0.0, 1.0, 0.0]).context("degenerate bounds")?;
    }
    let nearest = points.iter().map(|&p| -pose.to_camera(p)[2]).filter(|&z| z > 0.0).fold(f64::INFINITY, f64::min);
    ensure!(nearest.is_finite(), "no part of the scene is in front of the eye");
    Ok((pose, 1.0 / diopter_max / nearest))
}

/// Renders a scene file for `rph demo --scene FILE`: the file's own camera (or the default eye), hard
/// slabs, no scaling; `depth` for a colour PNG.
pub fn render_scene_file(
    path: &Path,
    depth: Option<PathBuf>,
    optics: &rph_core::optics::Optics,
    progress: &Progress,
) -> Result<Mpi> {
    let args =
        RenderArgs { depth, split: "hard".into(), scale: 1.0, camera_up: [0.0, 1.0, 0.0], ..RenderArgs::default() };
    render_input(path, &args, optics, progress)
}

/// True when `path` names a file `rph render` reads.
pub fn is_scene_file(path: &Path) -> bool {
    path.is_file() && InputKind::of(path).is_some()
}

/// Writes the ordinary (pinhole, all in focus) render of the MPI's centre view: its front-to-back
/// composite over black, as an 8-bit sRGB PNG.
pub fn write_centre_view(mpi: &Mpi, path: &Path) -> Result<()> {
    let [r, g, b] = render::composite::composite_mpi(mpi);
    let grid = |v: Vec<f32>| crate::grid::Grid::from_vec(mpi.width(), mpi.height(), v).expect("MPI-sized");
    let (r, g, b) = (grid(r), grid(g), grid(b));
    crate::io::image::write_rgb8(path, [&r, &g, &b], crate::io::image::Encoding::Linear)?;
    Ok(())
}

/// Runs a tile-row renderer under its own progress bar (`what`) and notes "`done` N layers in T s" with
/// the CPU time beside it (the wall time alone hides how busy the machine was).
fn timed(
    progress: &Progress,
    what: &str,
    done: &str,
    render: impl FnOnce(&indicatif::ProgressBar) -> Vec<raster::LayerPlanes>,
) -> Vec<raster::LayerPlanes> {
    let bar = progress.bar(0, what);
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let layers = render(&bar);
    bar.finish_and_clear();
    let secs = t.elapsed().as_secs_f64();
    progress.note(&format!("{done} {} layers in {secs:.3} s{}", layers.len(), cpu_note(cpu)));
    layers
}

/// CPU seconds (user + system) of this process so far, from /proc/self/stat (Linux); `None` elsewhere.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// ", 1.23 CPU-s" since `start`, or nothing where CPU time is not known.
fn cpu_note(start: Option<f64>) -> String {
    match (start, cpu_seconds()) {
        (Some(a), Some(b)) => format!(" ({:.2} CPU-s over all threads)", b - a),
        _ => String::new(),
    }
}
