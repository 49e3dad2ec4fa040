//! `rph demo`: scene -> holograms -> what a viewer sees, with an HTML report. The product's front door.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use rph_core::optics::{Optics, OpticsParams};
use serde_json::json;

use super::progress::Progress;
use super::{ConfigOpt, OutputOpt};
use crate::engine::{EngineOptions, core_holograms};
use crate::holo::{HoloOptions, Levels, reference_holograms};
use crate::io::atomic::{self, Existing};
use crate::io::{holo_dir, mpi_dir};
use crate::scene::{SceneKind, SceneParams};
use crate::sim::{self, SimOptions, SimResult};

/// The focal sweep animation (APNG) beside index.html, and its frame time.
const SWEEP: &str = "focal_sweep.png";
const SWEEP_MS: u16 = 250;
/// The ordinary render (the MPI's all-in-focus centre view) beside the focal stack in the report.
const RENDER_ROW: &str = "<h2>Ordinary render of the same view</h2><div class=\"row\"><figure><img src=\"render.png\">\
<figcaption>the MPI composited front to back from the eye (pinhole, everything in focus, no hologram)\
</figcaption></figure></div><h2>Focal stack";

/// Arguments of `rph demo`.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Output directory: mpi/, holo/, sim/, index.html and report.json.
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    out: PathBuf,
    /// Scene: pillars, planes, random or chart, an MPI directory, or a file `rph render` reads (.gltf,
    /// .glb, .obj, .ply splats, or a colour .png with --depth), rendered through the optics' camera.
    #[arg(long, default_value = "pillars")]
    scene: String,
    /// Depth map of an RGB-D --scene .png (16-bit PNG in mm, or .npy in metres).
    #[arg(long, value_name = "FILE")]
    depth: Option<PathBuf>,
    /// Reduced size (320 x 200, same optics otherwise): finishes in seconds.
    #[arg(long)]
    quick: bool,
    /// Time-multiplexed frames per colour, 1..=1024 (more frames, less speckle) [default: the LAE's
    /// frames (8 for the built-in encoder), or 2 without one].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=crate::io::holo_dir::MAX_FRAMES as i64))]
    frames: Option<u32>,
    /// Seed of the random phases [default: the seed the LAE was trained for (1 for the built-in encoder),
    /// or 0 without one].
    #[arg(long)]
    seed: Option<u64>,
    /// Seed of a generated --scene (random, planes, ...) [default: --seed]: other scenes under the same
    /// phases, which an LAE is bound to.
    #[arg(long)]
    scene_seed: Option<u64>,
    /// SLM phase levels: none, plm (TI PLM 16 levels) or uniform:BITS.
    #[arg(long, default_value = "plm")]
    levels: Levels,
    /// Which engine makes the holograms: core (rph-core: Q4.12 C-RSD, separable band-fit K = 9, f32 long
    /// hop) or reference (float64, an exact angular-spectrum hop for every gap; slow, and with the
    /// built-in encoder twice at 8 frames: add --lae none --frames 2 for a quicker look).
    #[arg(long, default_value = "core", value_parser = ["core", "reference"])]
    engine: String,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// A trained LAE (rph train's lae.rlae), or none: the report shows target / amplitude discard / LAE
    /// side by side. A file must fit the run: size, layers, frames, --seed and optics (use the optics.toml
    /// beside it). [default: the built-in 3D encoder (assets/lae/3d-green-t8-p64-window512: green, 8
    /// frames, seed 1, period 64) where it fits: the default optics at 1280 x 800 without --quick, and no
    /// other --frames or --seed; otherwise none]
    #[arg(long, value_name = "PATH|none", value_parser = super::demo_lae::parse_choice)]
    lae: Option<super::demo_lae::LaeChoice>,
    #[command(flatten)]
    config: ConfigOpt,
    #[command(flatten)]
    output: OutputOpt,
}

/// Runs `rph demo`.
pub fn run(args: &DemoArgs) -> Result<()> {
    let started = Instant::now();
    // Everything is built in a temporary directory, claimed before any work (a refusal comes at once)
    // and renamed into place at the end.
    let dir = atomic::AtomicDir::create(&args.out, Existing::from_force(args.output.force))?;
    let progress = Progress::new(args.quiet);
    let config = args.config.config.as_deref();
    let mut optics = crate::config::load_optics(config)?;
    if args.quick {
        optics = OpticsParams { width: 320, height: 200, ..*optics.params() }.validate()?;
    }
    let (lae, (frames, seed, period)) =
        super::demo_lae::choose(args.lae.as_ref(), &optics, (args.frames, args.seed), &progress)?;
    let mut seconds = Vec::new();

    let t = Instant::now();
    let generated = args.scene.parse::<SceneKind>();
    // The seed a generated scene is drawn with (none for an MPI directory or a file).
    let scene_seed = generated.is_ok().then_some(args.scene_seed.unwrap_or(seed));
    let (mpi, scene_name) = match generated {
        Ok(kind) => {
            let params = SceneParams::for_optics(scene_seed.unwrap_or(seed), &optics);
            (kind.generate(&params, &optics)?, kind.name().to_string())
        }
        Err(_) if Path::new(&args.scene).is_dir() => {
            (mpi_dir::load_mpi_for(Path::new(&args.scene), &optics, config)?, args.scene.clone())
        }
        Err(_) if super::render_cmd::is_scene_file(Path::new(&args.scene)) => {
            let file = Path::new(&args.scene);
            (super::render_cmd::render_scene_file(file, args.depth.clone(), &optics, &progress)?, args.scene.clone())
        }
        Err(e) => {
            anyhow::bail!(
                "--scene {}: expected a scene ({}), an existing MPI directory, or a .gltf/.glb/.obj/.ply/.png file",
                args.scene,
                e.expected
            )
        }
    };
    seconds.push(("scene", t.elapsed().as_secs_f64()));
    progress.note(&format!("scene {scene_name}: {} x {}, {} layers", mpi.width(), mpi.height(), mpi.layer_count()));

    let made_for = Some(crate::config::describe(config));
    mpi_dir::save_mpi(&dir.join("mpi"), &mpi, &mpi_dir::SaveOptions { made_for, ..Default::default() })?;
    super::render_cmd::write_centre_view(&mpi, &dir.join("render.png"))?;

    let t = Instant::now();
    let colours = rph_core::optics::Colour::ALL.to_vec();
    let bar = progress.bar(0, &format!("holograms ({} engine)", args.engine));
    let (set, engine_report) = if args.engine == "reference" {
        let options = HoloOptions { colours, frames, seed, phase_period: period, levels: args.levels };
        (reference_holograms(&mpi, &optics, &options, &bar)?, serde_json::Value::Null)
    } else {
        let options = EngineOptions { phase_period: period, ..EngineOptions::new(colours, frames, seed, args.levels) };
        let (set, report) = core_holograms(&mpi, &optics, &options, &bar)?;
        super::warn_saturation(&progress, report.saturated, "rph holo --arithmetic f32");
        (set, serde_json::to_value(&report)?)
    };
    bar.finish_and_clear();
    let holo_seconds = t.elapsed().as_secs_f64();
    seconds.push(("holograms", holo_seconds));
    holo_dir::save_holo(&dir.join("holo"), &set, Existing::Refuse)?;

    let t = Instant::now();
    let bar = progress.bar(0, "viewer simulation");
    let result = sim::simulate(&set, Some(&mpi), &SimOptions::default(), &bar)?;
    bar.finish_and_clear();
    seconds.push(("viewer simulation", t.elapsed().as_secs_f64()));
    if let Some(why) = &result.views_skipped {
        progress.warn(&format!("note: {why}"));
    }
    let source = json!({ "scene": scene_name, "frames": frames, "seed": seed, "scene_seed": scene_seed });
    let sim_dir = sim::report::write(&dir.join("sim"), &result, source, Existing::Refuse)?;
    let t = Instant::now();
    let focal: Vec<PathBuf> =
        result.planes.iter().map(|p| sim_dir.join(format!("focal_{:02}.png", p.layer.index))).collect();
    sim::sweep::write_sweep(&focal.iter().map(PathBuf::as_path).collect::<Vec<_>>(), &dir.join(SWEEP), SWEEP_MS)?;
    seconds.push(("focal sweep (APNG)", t.elapsed().as_secs_f64()));

    let mut lae_section = (String::new(), serde_json::Value::Null);
    if let Some(lae) = &lae {
        let t = Instant::now();
        let bar = progress.bar(0, "LAE holograms + simulation");
        let run = (frames, seed, period, args.levels);
        lae_section = super::demo_lae::compare(&dir, &mpi, &optics, lae, &args.engine, run, &result, &bar)?;
        bar.finish_and_clear();
        seconds.push(("LAE holograms and their viewer simulation", t.elapsed().as_secs_f64()));
    }
    let command = reproduce_command(args, frames, seed, lae.is_some());
    let report = json!({
        "lae": lae_section.1,
        "seed": seed,
        "scene_seed": scene_seed,
        "phase_period": period.map(|p| [p.x(), p.y()]),
        "command": command,
        "scene": scene_name,
        "width": optics.width(), "height": optics.height(), "layers": optics.layer_count(),
        "frames": frames, "levels": args.levels.to_string(),
        "engine": engine_name(&args.engine),
        "engine_report": engine_report,
        "seconds_per_rgb_frame": holo_seconds / frames as f64,
        "seconds": seconds.iter().map(|(k, v)| json!({"stage": k, "seconds": v})).collect::<Vec<_>>(),
        "metrics": "sim/metrics.json",
        "focal_sweep": SWEEP,
    });
    atomic::write_file(&dir.join("report.json"), serde_json::to_string_pretty(&report)?.as_bytes())?;
    let html = html_report(&optics, &result, &scene_name, (args, frames), &seconds, &command, &report["engine_report"])
        // The comparison goes right under the focal stack it compares with.
        .replacen("</div><h2>Focal sweep", &format!("</div>{}<h2>Focal sweep", lae_section.0), 1)
        .replacen("<h2>Focal stack", RENDER_ROW, 1);
    atomic::write_file(&dir.join("index.html"), html.as_bytes())?;
    let out = dir.commit().context("moving the demo into place")?;
    progress.note(&format!(
        "wrote {} in {:.1} s: open {}",
        out.display(),
        started.elapsed().as_secs_f64(),
        out.join("index.html").display()
    ));
    Ok(())
}

fn engine_name(engine: &str) -> &'static str {
    if engine == "reference" {
        "float64 reference pipeline (exact angular-spectrum hop for every gap)"
    } else {
        "rph-core (Q4.12 fixed-point C-RSD, separable band-fit K = 9, f32 long hop on a 5-smooth rustfft grid)"
    }
}

fn reproduce_command(args: &DemoArgs, frames: u32, seed: u64, with_lae: bool) -> String {
    let mut c = format!(
        "rph demo --out {} --scene {} --frames {} --seed {} --levels {} --engine {}",
        args.out.display(),
        args.scene,
        frames,
        seed,
        args.levels,
        args.engine
    );
    match (&args.lae, with_lae) {
        (Some(super::demo_lae::LaeChoice::File(l)), _) => c.push_str(&format!(" --lae {}", l.display())),
        // The built-in encoder is the default; a run without one says so (it might fit the rerun).
        (_, false) => c.push_str(" --lae none"),
        (_, true) => {}
    }
    if let Some(s) = args.scene_seed {
        c.push_str(&format!(" --scene-seed {s}"));
    }
    if let Some(d) = &args.depth {
        c.push_str(&format!(" --depth {}", d.display()));
    }
    if args.quick {
        c.push_str(" --quick");
    }
    if let Some(cfg) = &args.config.config {
        let _ = write!(c, " --config {}", cfg.display());
    }
    c
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A self-contained report (relative links to the PNGs beside it; no network).
fn html_report(
    optics: &Optics,
    result: &SimResult,
    scene: &str,
    (args, frames): (&DemoArgs, u32),
    seconds: &[(&str, f64)],
    command: &str,
    engine: &serde_json::Value,
) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>rph demo: {}</title><style>\
         body{{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em}}\
         img{{width:100%;image-rendering:pixelated}} figure{{margin:0}} figcaption{{font-size:90%;color:#444}}\
         .row{{display:grid;grid-template-columns:repeat(3,1fr);gap:1em;margin-bottom:1em}}\
         table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}}\
         code{{background:#eee;padding:2px 4px}}</style></head><body>",
        esc(scene)
    );
    let _ = write!(
        h,
        "<h1>rph demo: {}</h1><p>{} x {} px, {} layers, {} frame(s) per colour, levels {}; holograms from the \
         {}; the viewer simulation is float64. Reproduce with <code>{}</code>.</p>",
        esc(scene),
        optics.width(),
        optics.height(),
        optics.layer_count(),
        frames,
        args.levels,
        engine_name(&args.engine),
        esc(command)
    );
    let n = result.planes.len();
    let picks = [(0, "far (0 D end)"), (n / 2, "middle"), (n.saturating_sub(1), "near")];
    h.push_str("<h2>Focal stack: simulated (top) and target (bottom)</h2><div class=\"row\">");
    for (i, label) in picks {
        if let Some(p) = result.planes.get(i) {
            let _ = write!(
                h,
                "<figure><img src=\"sim/focal_{:02}.png\"><figcaption>focus {label}: layer {}, {:.2} D</figcaption></figure>",
                p.layer.index, p.layer.index, p.layer.diopter
            );
        }
    }
    h.push_str("</div><div class=\"row\">");
    for (i, _) in picks {
        if let Some(p) = result.planes.get(i) {
            let _ = write!(
                h,
                "<figure><img src=\"sim/target_{:02}.png\"><figcaption>target</figcaption></figure>",
                p.layer.index
            );
        }
    }
    let _ = write!(
        h,
        "</div><h2>Focal sweep</h2><div class=\"row\"><figure><img src=\"{SWEEP}\"><figcaption>all {n} focal \
         planes, far to near, {SWEEP_MS} ms each (animated PNG)</figcaption></figure></div>"
    );
    match &result.views_skipped {
        Some(why) => {
            let _ = write!(h, "<h2>Pupil views</h2><p>{}</p>", esc(why));
        }
        None => {
            let _ = write!(
                h,
                "<h2>Pupil views (focus at layer {}) and parallax</h2><div class=\"row\">\
                 <figure><img src=\"sim/view_left.png\"><figcaption>left pupil</figcaption></figure>\
                 <figure><img src=\"sim/view_right.png\"><figcaption>right pupil</figcaption></figure>\
                 <figure><img src=\"sim/parallax_red_cyan.png\"><figcaption>red: left view, cyan: right view</figcaption></figure></div>",
                result.view_layer.index
            );
        }
    }
    h.push_str(
        "<h2>Scores per plane</h2><p>PSNR on linear intensity after the least-squares scale (mean-ratio scale in \
         brackets), SSIM on sRGB, speckle contrast on the target's flat regions.</p><table><tr><th>layer</th><th>D</th>",
    );
    for c in ["red", "green", "blue"] {
        let _ = write!(h, "<th>{c} PSNR dB</th><th>{c} SSIM</th><th>{c} speckle</th>");
    }
    h.push_str("</tr>");
    for p in &result.planes {
        let _ = write!(h, "<tr><td>{}</td><td>{:.2}</td>", p.layer.index, p.layer.diopter);
        for s in &p.scores {
            match s {
                Some(s) => {
                    let _ = write!(
                        h,
                        "<td>{:.2} ({:.2})</td><td>{}</td><td>{}</td>",
                        s.psnr_ls.db,
                        s.psnr_mean_ratio.db,
                        s.ssim_srgb.map_or("-".into(), |v| format!("{v:.3}")),
                        s.speckle.map_or("-".into(), |k| format!("{:.3}", k.contrast))
                    );
                }
                None => h.push_str("<td>-</td><td>-</td><td>-</td>"),
            }
        }
        h.push_str("</tr>");
    }
    h.push_str("</table><h2>Time per stage</h2><table><tr><th>stage</th><th>seconds</th></tr>");
    // The viewer's sub-stages go right under the viewer simulation's row.
    let viewer = result.seconds.iter().map(|(k, v)| (format!("&nbsp;&nbsp;of which {k}"), *v));
    let mut viewer = Some(viewer);
    for (k, v) in seconds {
        let _ = write!(h, "<tr><td style=\"text-align:left\">{k}</td><td>{v:.2}</td></tr>");
        if *k == "viewer simulation" {
            for (k, v) in viewer.take().into_iter().flatten() {
                let _ = write!(h, "<tr><td style=\"text-align:left\">{k}</td><td>{v:.2}</td></tr>");
            }
        }
    }
    h.push_str("</table>");
    if let Some(fields) = engine.as_object() {
        h.push_str("<h2>Engine</h2><table><tr><th>figure</th><th>value</th></tr>");
        for key in [
            "seconds_per_frame",
            "saturated",
            "work",
            "colours_skipped",
            "crsd_halo_rows",
            "long_hop_pad_px",
            "working_set_bytes",
            "long_hop_bytes",
            "kernel_size",
            "kernel_design",
            "separable",
            "arithmetic",
            "stages",
        ] {
            if let Some(v) = fields.get(key) {
                let _ = write!(
                    h,
                    "<tr><td style=\"text-align:left\">{key}</td><td style=\"text-align:left\">{}</td></tr>",
                    esc(&v.to_string())
                );
            }
        }
        h.push_str("</table>");
    }
    let _ = write!(
        h,
        "<h2>Optics</h2><pre>{}</pre><p>Numbers for scripts: <a href=\"report.json\">report.json</a>, \
         <a href=\"sim/metrics.json\">sim/metrics.json</a>.</p></body></html>",
        esc(&super::config_cmd::layer_table(optics))
    );
    h
}
