//! What `rph bench` runs: one configuration per row, varied one factor at a time around the default, plus
//! the full K x design grid and the baselines. Not a full factorial (that would be thousands of rows).

use rph_core::kernel::{Design, KernelSpec, SUPPORTED_K};
use serde::Serialize;

use crate::engine::Arithmetic;

/// The bench's two scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SceneChoice {
    /// `pillars`: an opaque wall on the farthest layer, so every gap propagates a lit field.
    Dense,
    /// `sparse`: about 10 % of the pixels of 3 of the layers.
    Sparse,
}

impl SceneChoice {
    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            SceneChoice::Dense => "dense",
            SceneChoice::Sparse => "sparse",
        }
    }
}

/// The long hop from the front layer back to the SLM.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Hop {
    /// The engine's full-frame power-of-two FFT (hard band edge).
    Full,
    /// Overlap-save tiles of this FFT side, with [`TILE_TAPER`] and [`TILE_TOLERANCE`].
    Tiled(usize),
}

/// Band-edge taper of the tiled hop (a taper is what lets a finite halo reach a tolerance).
pub const TILE_TAPER: f64 = 0.1;
/// Relative-L2 tolerance the tiled hop's halo is sized for.
pub const TILE_TOLERANCE: f64 = 1e-3;

impl Hop {
    /// Name in tables.
    pub fn name(self) -> String {
        match self {
            Hop::Full => "full".into(),
            Hop::Tiled(t) => format!("tiled-{t}"),
        }
    }
}

/// How a row's holograms are made.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Method {
    /// rph-core, one step: C-RSD, long hop, amplitude discard (identity LAE).
    Engine,
    /// The float64 pipeline with an exact ASM per gap (the yardstick; its errors are 0 by definition).
    Reference,
    /// Gerchberg-Saxton towards the middle focal plane's target, float64.
    GerchbergSaxton {
        /// Rounds.
        iterations: u32,
    },
    /// Adam on the SLM phase against the focal-stack loss, float64, started from the engine's pattern.
    Adam {
        /// Iterations.
        iterations: u32,
    },
}

impl Method {
    /// Name in tables.
    pub fn name(self) -> String {
        match self {
            Method::Engine => "rph one-step".into(),
            Method::Reference => "f64 reference".into(),
            Method::GerchbergSaxton { iterations } => format!("GS x{iterations}"),
            Method::Adam { iterations } => format!("Adam x{iterations}"),
        }
    }
}

/// One row of the bench.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Variant {
    /// Which factor the row varies ("default", "K x design", "arithmetic", ...).
    pub group: &'static str,
    /// How the holograms are made.
    pub method: Method,
    /// The scene.
    pub scene: SceneChoice,
    /// Kernel side.
    pub kernel_size: u32,
    /// Kernel design.
    #[serde(serialize_with = "design_name")]
    pub design: Design,
    /// Separable kernels.
    pub separable: bool,
    /// Field arithmetic.
    pub arithmetic: Arithmetic,
    /// Long hop.
    pub hop: Hop,
    /// Skip zero fields and transparent rows.
    pub skip: bool,
    /// Most gaps per merged step over empty layers (1: none).
    pub merge_gaps: u32,
    /// Time-multiplexed frames.
    pub frames: u32,
}

fn design_name<S: serde::Serializer>(d: &Design, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(d.name())
}

impl Variant {
    /// The engine's default configuration on the dense scene, T = 1.
    pub fn default_engine() -> Self {
        let r = KernelSpec::recommended(0.0, 520e-9, 10.8e-6);
        Variant {
            group: "default",
            method: Method::Engine,
            scene: SceneChoice::Dense,
            kernel_size: r.k,
            design: r.design,
            separable: r.separable,
            arithmetic: Arithmetic::Fixed,
            hop: Hop::Full,
            skip: true,
            merge_gaps: 1,
            frames: 1,
        }
    }

    /// A short label: `K9 band-fit sep Q12 full skip T1 dense` (baselines: their method and scene).
    pub fn label(&self) -> String {
        match self.method {
            Method::Engine => format!(
                "K{} {} {} {} {}{}{} T{} {}",
                self.kernel_size,
                self.design.name(),
                if self.separable { "sep" } else { "2-D" },
                match self.arithmetic {
                    Arithmetic::Fixed => "Q12",
                    Arithmetic::F32 => "f32",
                },
                self.hop.name(),
                if self.skip { " skip" } else { " noskip" },
                if self.merge_gaps > 1 { format!(" merge{}", self.merge_gaps) } else { String::new() },
                self.frames,
                self.scene.name()
            ),
            m => format!("{} T{} {}", m.name(), self.frames, self.scene.name()),
        }
    }

    /// Whether the row's field can be compared with the reference's (the one-step engine only: the
    /// iterative baselines make other holograms on purpose).
    pub fn has_field(&self) -> bool {
        self.method == Method::Engine
    }
}

/// The rows of a run: `quick` is the few-combination set the CLI test runs.
pub fn plan(quick: bool) -> Vec<Variant> {
    let d = Variant::default_engine();
    let with = |group: &'static str, f: &dyn Fn(&mut Variant)| {
        let mut v = d.clone();
        v.group = group;
        f(&mut v);
        v
    };
    let mut rows = vec![d.clone(), with("baseline", &|v| v.method = Method::Reference)];
    let (gs, adam) = if quick { (3, 3) } else { (20, 10) };
    rows.push(with("baseline", &|v| v.method = Method::GerchbergSaxton { iterations: gs }));
    rows.push(with("baseline", &|v| v.method = Method::Adam { iterations: adam }));
    if quick {
        rows.push(with("arithmetic", &|v| v.arithmetic = Arithmetic::F32));
        rows.push(with("K x design", &|v| v.kernel_size = 5));
        rows.push(with("K x design", &|v| {
            v.design = Design::Crop;
            v.separable = false;
        }));
        rows.push(with("long hop", &|v| v.hop = Hop::Tiled(1024)));
        rows.push(with("skipping", &|v| v.skip = false));
        rows.push(with("skipping", &|v| v.scene = SceneChoice::Sparse));
        rows.push(with("skipping", &|v| {
            v.scene = SceneChoice::Sparse;
            v.skip = false;
        }));
        rows.push(with("merging", &|v| {
            v.scene = SceneChoice::Sparse;
            v.merge_gaps = 3;
        }));
        rows.push(with("frames", &|v| v.frames = 4));
        return rows;
    }
    for k in SUPPORTED_K {
        for design in Design::ALL {
            for separable in [true, false] {
                if (k, design, separable) != (d.kernel_size, d.design, d.separable) {
                    rows.push(with("K x design", &|v| {
                        v.kernel_size = k;
                        v.design = design;
                        v.separable = separable;
                    }));
                }
            }
        }
    }
    rows.push(with("arithmetic", &|v| v.arithmetic = Arithmetic::F32));
    for t in [1024, 2048] {
        rows.push(with("long hop", &|v| v.hop = Hop::Tiled(t)));
    }
    rows.push(with("skipping", &|v| v.skip = false));
    rows.push(with("skipping", &|v| v.scene = SceneChoice::Sparse));
    rows.push(with("skipping", &|v| {
        v.scene = SceneChoice::Sparse;
        v.skip = false;
    }));
    for m in [2, 3, 4] {
        rows.push(with("merging", &|v| {
            v.scene = SceneChoice::Sparse;
            v.merge_gaps = m;
        }));
    }
    for t in [8, 24] {
        rows.push(with("frames", &|v| v.frames = t));
        rows.push(with("frames", &|v| {
            v.frames = t;
            v.method = Method::Reference;
        }));
    }
    rows
}
