//! `rph render` end to end: the sample scene as glTF and splats, OBJ, RGB-D, bad input, and the
//! rendered MPI going on through `rph holo` and `rph demo --scene FILE`.

mod common;

use common::{failed, ok_stderr, rph};

use std::path::Path;

use rph_host::io::image::{Depth, encode_png};
use rph_host::io::mpi_dir::load_mpi;

/// The default display at a quarter of its size (same field of view: pixels 4 x larger).
const QUARTER: &str = "[slm]\nwidth = 320\nheight = 200\npitch_um = 43.2\n";

fn occupied(dir: &Path) -> Vec<usize> {
    let mpi = load_mpi(dir).unwrap();
    (0..mpi.layer_count()).filter(|&i| !mpi.layer(i).is_empty()).collect()
}

#[test]
fn renders_the_sample_scene_from_gltf_and_splats_and_holo_reads_it() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("quarter.toml"), QUARTER).unwrap();
    ok_stderr(&rph(&["render", "--write-sample", "sample"], d));
    assert!(d.join("sample/sample.glb").is_file() && d.join("sample/sample_splats.ply").is_file());
    let q = ["--config", "quarter.toml", "--quiet"];
    ok_stderr(&rph(&[&["render", "sample/sample.glb", "--out", "mpi"][..], &q].concat(), d));
    let layers = occupied(&d.join("mpi"));
    // Content from 5 D (the closest sphere, layer 17) to 0.29 D (the wall, layer 1).
    assert!(layers.contains(&1) && layers.contains(&4) && layers.contains(&17), "{layers:?}");
    // An existing output is refused without --force, and nothing of it is touched.
    let e = failed(&rph(&[&["render", "sample/sample.glb", "--out", "mpi", "--split", "linear"][..], &q].concat(), d));
    assert!(e.contains("mpi"), "{e}");
    ok_stderr(&rph(
        &[&["render", "sample/sample.glb", "--out", "mpi", "--split", "linear", "--force"][..], &q].concat(),
        d,
    ));
    ok_stderr(&rph(&[&["render", "sample/sample_splats.ply", "--out", "splats"][..], &q].concat(), d));
    let splat_layers = occupied(&d.join("splats"));
    assert!(splat_layers.len() >= 8 && splat_layers.contains(&4), "{splat_layers:?}");
    // The MPI is what `rph holo` reads.
    ok_stderr(&rph(&["holo", "mpi", "--out", "holo", "--config", "quarter.toml", "--frames", "1", "--quiet"], d));
    assert!(d.join("holo/holo.json").is_file());
}

#[test]
fn fit_and_camera_flags_frame_an_obj_with_its_material() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("quarter.toml"), QUARTER).unwrap();
    // A 2 x 2 unit square (say, millimetres) around the origin, textured.
    let tex = encode_png(2, 2, 3, Depth::Eight, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]).unwrap();
    std::fs::write(d.join("t.png"), tex).unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl a\nKd 1 1 1\nmap_Kd t.png\n").unwrap();
    std::fs::write(
        d.join("q.obj"),
        "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    let q = ["--config", "quarter.toml", "--quiet"];
    // Without --fit the square sits at the eye (depth 0): nothing in front.
    ok_stderr(&rph(&[&["render", "q.obj", "--out", "plain"][..], &q].concat(), d));
    assert!(occupied(&d.join("plain")).is_empty());
    // --fit: eye on +Z looking at the centre, scaled so the square is at 1 / 6 D: the last layer.
    ok_stderr(&rph(&[&["render", "q.obj", "--out", "fit", "--fit", "--scale", "0.001"][..], &q].concat(), d));
    assert_eq!(occupied(&d.join("fit")), vec![20]);
    // An explicit camera 0.5 m in front: 2 D, layer 7 (2.1 D; slab 1.95..2.25).
    ok_stderr(&rph(
        &[&["render", "q.obj", "--out", "cam", "--camera-eye", "0,0,0.5", "--camera-target", "0,0,0"][..], &q].concat(),
        d,
    ));
    assert_eq!(occupied(&d.join("cam")), vec![7]);
    let mpi = load_mpi(&d.join("cam")).unwrap();
    let l = mpi.layer(7);
    // Centre pixel: alpha 1; the four texels blend there (bilinear at the texture's centre).
    let (x, y) = (160, 100);
    assert_eq!(l.alpha[(x, y)], 1.0);
    let e = failed(&rph(
        &[&["render", "q.obj", "--out", "x", "--camera-eye", "0,0,0", "--camera-target", "0,0,0"][..], &q].concat(),
        d,
    ));
    assert!(e.contains("do not define a view"), "{e}");
}

#[test]
fn rgbd_goes_to_layers_and_says_it_has_no_hidden_content() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("quarter.toml"), QUARTER).unwrap();
    let (w, h) = (64usize, 40usize);
    let colour: Vec<f32> = (0..w * h).flat_map(|_| [0.8, 0.4, 0.2]).collect();
    std::fs::write(d.join("c.png"), encode_png(w, h, 3, Depth::Eight, &colour).unwrap()).unwrap();
    // Left half 2000 mm (0.5 D: layer 2), right half 250 mm (4 D: layer 13).
    let depth: Vec<f32> = (0..w * h).map(|i| if i % w < w / 2 { 2000.0 } else { 250.0 } / 65535.0).collect();
    std::fs::write(d.join("d.png"), encode_png(w, h, 1, Depth::Sixteen, &depth).unwrap()).unwrap();
    let q = ["--config", "quarter.toml"];
    let note = ok_stderr(&rph(&[&["render", "c.png", "--depth", "d.png", "--out", "mpi"][..], &q].concat(), d));
    assert!(note.contains("no hidden content"), "{note}");
    assert_eq!(occupied(&d.join("mpi")), vec![2, 13]);
    // The same depth as .npy in metres (float32), with a no-data pixel (NaN) and a bad shape refused.
    let mut metres: Vec<f64> = (0..w * h).map(|i| if i % w < w / 2 { 2.0 } else { 0.25 }).collect();
    metres[0] = f64::NAN;
    let plane = rph_host::grid::Grid::from_vec(w, h, metres).unwrap();
    rph_host::io::npy::write_plane_f32(&d.join("d.npy"), &plane).unwrap();
    ok_stderr(&rph(&[&["render", "c.png", "--depth", "d.npy", "--out", "npy", "--dilate", "2"][..], &q].concat(), d));
    assert_eq!(occupied(&d.join("npy")), vec![2, 13]);
    let small = rph_host::grid::Grid::from_vec(2, 2, vec![1.0; 4]).unwrap();
    rph_host::io::npy::write_plane_f32(&d.join("small.npy"), &small).unwrap();
    let e = failed(&rph(&[&["render", "c.png", "--depth", "small.npy", "--out", "x"][..], &q].concat(), d));
    assert!(e.contains("small.npy: 2 x 2: expected the colour image's size, 64 x 40"), "{e}");
    let e = failed(&rph(&[&["render", "c.png", "--out", "x"][..], &q].concat(), d));
    assert!(e.contains("c.png: a colour PNG needs --depth"), "{e}");
    // 8-bit depth is refused: millimetres need 16 bits.
    std::fs::write(d.join("d8.png"), encode_png(w, h, 1, Depth::Eight, &vec![0.5; w * h]).unwrap()).unwrap();
    let e = failed(&rph(&[&["render", "c.png", "--depth", "d8.png", "--out", "x"][..], &q].concat(), d));
    assert!(e.contains("d8.png") && e.contains("expected a 16-bit grey PNG"), "{e}");
    let help = rph(&["render", "--help"], d);
    assert!(String::from_utf8_lossy(&help.stdout).contains("NO HIDDEN CONTENT"));
}

#[test]
fn bad_inputs_are_refused_naming_the_file_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("quarter.toml"), QUARTER).unwrap();
    let q = ["--config", "quarter.toml", "--quiet"];
    // A complete 3DGS header declaring 10^9 vertices (56 GB) in a 400-byte file.
    let mut huge = String::from("ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n");
    for p in ["x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2"] {
        huge.push_str(&format!("property float {p}\n"));
    }
    huge.push_str(
        "property float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\nend_header\n",
    );
    let cases: [(&str, &[u8], &str); 5] = [
        ("huge.ply", huge.as_bytes(), "huge.ply: header declares 1000000000 vertices"),
        ("junk.glb", b"glTF\x02\x00\x00\x00junk", "junk.glb: not a valid glTF"),
        ("junk.gltf", b"{\"asset\": 3}", "junk.gltf: not a valid glTF"),
        ("bad.obj", b"v 1 2\nf 1 1 1\n", "bad.obj"),
        ("scene.stl", b"solid x\n", "scene.stl: unknown input kind"),
    ];
    for (name, bytes, needle) in cases {
        std::fs::write(d.join(name), bytes).unwrap();
        let e = failed(&rph(&[&["render", name, "--out", "out"][..], &q].concat(), d));
        assert!(e.contains(needle), "{name}: {e}");
        assert!(!d.join("out").exists(), "{name}: output written");
    }
    let e = failed(&rph(&[&["render", "missing.glb", "--out", "out"][..], &q].concat(), d));
    assert!(e.contains("missing.glb: cannot read"), "{e}");
}

#[test]
fn demo_renders_a_scene_file_and_shows_the_ordinary_render() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok_stderr(&rph(&["render", "--write-sample", "sample"], d));
    ok_stderr(&rph(
        &["demo", "--quick", "--scene", "sample/sample.glb", "--out", "demo", "--frames", "1", "--quiet"],
        d,
    ));
    assert!(d.join("demo/render.png").is_file());
    let html = std::fs::read_to_string(d.join("demo/index.html")).unwrap();
    assert!(html.contains("Ordinary render of the same view") && html.contains("render.png"));
}
