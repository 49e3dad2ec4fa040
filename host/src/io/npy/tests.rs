//! Tests against golden files written by NumPy 2.4 (`testdata/gen_npy.py`), plus every error path.

use super::*;

macro_rules! golden {
    ($name:literal) => {
        include_bytes!(concat!("../testdata/", $name)).as_slice()
    };
}

fn r() -> Vec<f64> {
    vec![0.5, -1.25, 3.0, 1e-3, 2.0, -0.0]
}

fn c() -> Vec<Complex64> {
    [(1.0, 2.0), (-3.5, 0.25), (0.0, 0.0), (4.0, 0.0), (0.0, 5.0), (-6.0, -7.0)]
        .iter()
        .map(|&(a, b)| Complex64::new(a, b))
        .collect()
}

fn problem(bytes: &[u8]) -> Problem {
    let e = parse(bytes, "x.npy").unwrap_err();
    assert!(e.to_string().starts_with("x.npy: "), "{e}");
    e.problem
}

/// A version 1.0 file with the given header text and data.
fn file(header: &str, data: &[u8]) -> Vec<u8> {
    let mut v = b"\x93NUMPY\x01\x00".to_vec();
    v.extend_from_slice(&(header.len() as u16).to_le_bytes());
    v.extend_from_slice(header.as_bytes());
    v.extend_from_slice(data);
    v
}

#[test]
fn reads_every_dtype_numpy_wrote() {
    let a = parse(golden!("f8_2x3.npy"), "t").unwrap();
    assert_eq!(a.shape, [2, 3]);
    assert_eq!(a.data, NpyData::F8(r()));
    let a = parse(golden!("f4_2x3.npy"), "t").unwrap();
    assert_eq!(a.data, NpyData::F4(r().iter().map(|&x| x as f32).collect()));
    let a = parse(golden!("c16_2x3.npy"), "t").unwrap();
    assert_eq!(a.data, NpyData::C16(c()));
    let a = parse(golden!("c8_2x3.npy"), "t").unwrap();
    let want: Vec<Complex32> = c().iter().map(|z| Complex32::new(z.re as f32, z.im as f32)).collect();
    assert_eq!(a.data, NpyData::C8(want));
    let a = parse(golden!("u1_2x3.npy"), "t").unwrap();
    assert_eq!(a.data, NpyData::U1(vec![0, 1, 2, 253, 254, 255]));
}

#[test]
fn reads_versions_2_and_3_and_other_ranks() {
    for v in [golden!("f8_2x3_v2.npy"), golden!("f8_2x3_v3.npy")] {
        assert_eq!(parse(v, "t").unwrap(), NpyArray { shape: vec![2, 3], data: NpyData::F8(r()) });
    }
    assert_eq!(parse(golden!("f8_1d.npy"), "t").unwrap().shape, [3]);
    let s = parse(golden!("f8_0d.npy"), "t").unwrap();
    assert_eq!((s.shape.len(), s.data), (0, NpyData::F8(vec![7.0])));
}

#[test]
fn fortran_order_is_transposed_into_c_order() {
    let a = parse(golden!("f8_2x3_fortran.npy"), "t").unwrap();
    assert_eq!(a, NpyArray { shape: vec![2, 3], data: NpyData::F8(r()) });
    // np.arange(12).reshape(2, 2, 3) in Fortran order: C order must read 0..12 again.
    let a = parse(golden!("f4_2x2x3_fortran.npy"), "t").unwrap();
    assert_eq!(a.shape, [2, 2, 3]);
    assert_eq!(a.data, NpyData::F4((0..12).map(|x| x as f32).collect()));
}

#[test]
fn writer_is_byte_identical_with_numpy() {
    let enc = |shape: Vec<usize>, data| encode(&NpyArray { shape, data }).unwrap();
    assert_eq!(enc(vec![2, 3], NpyData::F8(r())), golden!("f8_2x3.npy"));
    assert_eq!(enc(vec![2, 3], NpyData::C16(c())), golden!("c16_2x3.npy"));
    assert_eq!(enc(vec![2, 3], NpyData::U1(vec![0, 1, 2, 253, 254, 255])), golden!("u1_2x3.npy"));
    assert_eq!(enc(vec![3], NpyData::F8(vec![1.0, 2.0, 3.0])), golden!("f8_1d.npy"));
    assert_eq!(enc(vec![], NpyData::F8(vec![7.0])), golden!("f8_0d.npy"));
    let f4: Vec<f32> = r().iter().map(|&x| x as f32).collect();
    assert_eq!(enc(vec![2, 3], NpyData::F4(f4)), golden!("f4_2x3.npy"));
}

#[test]
fn big_header_switches_to_version_2_and_reads_back() {
    // 40 000 ones in the shape make the header longer than 65535 bytes.
    let shape = vec![1usize; 40_000];
    let a = NpyArray { shape: vec![1; MAX_DIMS], data: NpyData::U1(vec![9]) };
    let bytes = encode(&a).unwrap();
    assert_eq!(bytes[6], 1);
    assert_eq!(parse(&bytes, "t").unwrap(), a);
    let bytes = encode(&NpyArray { shape, data: NpyData::U1(vec![9]) }).unwrap();
    assert_eq!((bytes[6], bytes.len() % 64), (2, 1));
    // ... which our reader refuses for its rank, not its version.
    assert_eq!(problem(&bytes), Problem::TooManyDims(MAX_DIMS + 1));
}

#[test]
fn path_helpers_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("f.npy");
    let field = Grid::from_fn(5, 3, |x, y| Complex64::new(x as f64 - 0.5, y as f64 * 1e-300));
    write_field(&p, &field).unwrap();
    assert_eq!(read_field(&p).unwrap(), field);
    let plane = Grid::from_fn(4, 2, |x, y| (x * 10 + y) as f64 / 3.0);
    write_plane_f64(&p, &plane).unwrap();
    assert_eq!(read_plane(&p).unwrap(), plane);
    write_plane_f32(&p, &plane).unwrap();
    let back = read_plane(&p).unwrap();
    assert_eq!(back, plane.map(|&x| x as f32 as f64));
    assert_eq!(read_field(&p).unwrap()[(3, 1)], Complex64::new(back[(3, 1)], 0.0));
    let bytes = Grid::from_fn(3, 2, |x, y| (x + 3 * y) as u8);
    write_u8_plane(&p, &bytes).unwrap();
    assert_eq!(read_u8_plane(&p).unwrap(), bytes);
    assert_eq!(read_plane(&p).unwrap()[(2, 1)], 5.0);
}

#[test]
fn conversions_refuse_what_would_lose_data() {
    let c = parse(golden!("c16_2x3.npy"), "t").unwrap();
    assert!(matches!(c.clone().into_plane(), Err(Problem::Convert { got: "<c16", .. })));
    assert!(matches!(c.into_u8_plane(), Err(Problem::Convert { .. })));
    let one_d = parse(golden!("f8_1d.npy"), "t").unwrap();
    assert_eq!(one_d.into_field(), Err(Problem::Dims { expected: 2, got: vec![3] }));
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("c.npy");
    std::fs::write(&p, golden!("c16_2x3.npy")).unwrap();
    let e = read_plane(&p).unwrap_err().to_string();
    assert!(e.contains("c.npy") && e.contains("<c16"), "{e}");
    let e = read_field(&d.path().join("missing.npy")).unwrap_err().to_string();
    assert!(e.contains("missing.npy"), "{e}");
}

#[test]
fn refuses_other_dtypes_and_byte_orders() {
    assert_eq!(problem(golden!("f8_2x3_be.npy")), Problem::BigEndian(">f8".into()));
    assert_eq!(problem(golden!("i4_2x3.npy")), Problem::UnsupportedDType("<i4".into()));
    let rec = file("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (1,), }\n", &[0; 8]);
    assert!(matches!(problem(&rec), Problem::UnsupportedDType(_)));
    // `<u1` is accepted as a synonym of `|u1`.
    let u = file("{'descr': '<u1', 'fortran_order': False, 'shape': (2,)}", &[4, 5]);
    assert_eq!(parse(&u, "t").unwrap().data, NpyData::U1(vec![4, 5]));
}

#[test]
fn header_variants_numpy_and_hand_writers_produce() {
    for h in [
        "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }",
        "{'descr':'<f8','fortran_order':False,'shape':(2,)}",
        "{\"shape\": (2,), \"descr\": \"<f8\", \"fortran_order\": False}\n",
        "{ 'descr' : '<f8' , 'fortran_order' : False , 'shape' : ( 2L , ) , }   \n",
    ] {
        let a = parse(&file(h, &[0; 16]), "t").unwrap_or_else(|e| panic!("{h}: {e}"));
        assert_eq!(a.shape, [2], "{h}");
    }
}

#[test]
fn malformed_headers_are_errors() {
    for h in [
        "",
        "{",
        "{'descr': '<f8', 'fortran_order': False}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'extra': 1}",
        "{'descr': '<f8', 'descr': '<f8', 'fortran_order': False, 'shape': (2,)}",
        "{'descr': '<f8', 'fortran_order': 0, 'shape': (2,)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (2)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (-2,)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (2,,)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999999,)}",
        "{'descr': '<f8, 'fortran_order': False, 'shape': (2,)}",
        "{'descr': '<f\\x38', 'fortran_order': False, 'shape': (2,)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)} x",
    ] {
        let p = problem(&file(h, &[0; 16]));
        assert!(matches!(p, Problem::Header { .. }), "{h}: {p:?}");
    }
}

#[test]
fn preamble_errors() {
    assert_eq!(problem(b""), Problem::TruncatedHeader { needed: 10, have: 0 });
    assert_eq!(problem(b"\x93NUM"), Problem::TruncatedHeader { needed: 10, have: 4 });
    assert_eq!(problem(b"PK\x03\x04 not npy"), Problem::Magic);
    assert_eq!(problem(b"\x93NUMPY\x04\x00\x00\x00"), Problem::Version(4, 0));
    assert_eq!(problem(b"\x93NUMPY\x02\x00\x10"), Problem::TruncatedHeader { needed: 12, have: 9 });
    assert_eq!(problem(b"\x93NUMPY\x01\x00\x10\x00{}"), Problem::TruncatedHeader { needed: 26, have: 12 });
    assert_eq!(problem(b"\x93NUMPY\x02\x00\xff\xff\xff\xff"), Problem::HeaderTooLong(u32::MAX as usize));
    let mut v3 = b"\x93NUMPY\x03\x00\x02\x00\x00\x00".to_vec();
    v3.extend_from_slice(b"\xff}");
    assert!(matches!(problem(&v3), Problem::Header { .. }));
}

#[test]
fn absurd_shapes_are_refused_before_allocating() {
    let huge = file("{'descr': '<c16', 'fortran_order': False, 'shape': (4294967296, 4294967296, 16)}", &[]);
    assert!(matches!(problem(&huge), Problem::ShapeOverflow(_)));
    // A product that fits usize but whose byte count overflows.
    let bytes = file(&format!("{{'descr': '<c16', 'fortran_order': False, 'shape': ({},)}}", usize::MAX / 8), &[]);
    assert!(matches!(problem(&bytes), Problem::ShapeOverflow(_)));
    // Plausible-looking but far larger than the file: refused, nothing allocated.
    let big = file("{'descr': '<f8', 'fortran_order': False, 'shape': (100000, 100000)}", &[0; 64]);
    assert_eq!(
        problem(&big),
        Problem::TruncatedData { shape: vec![100000, 100000], dtype: "<f8", needed: 80_000_000_000, have: 64 }
    );
}

#[test]
fn truncated_and_trailing_data() {
    let g = golden!("f8_2x3.npy");
    assert!(matches!(problem(&g[..g.len() - 1]), Problem::TruncatedData { needed: 48, have: 47, .. }));
    let mut long = g.to_vec();
    long.push(0);
    assert_eq!(problem(&long), Problem::TrailingData(1));
    // Zero-sized arrays are fine.
    let z = parse(&file("{'descr': '<f8', 'fortran_order': True, 'shape': (0, 3)}", &[]), "t").unwrap();
    assert_eq!(z.clone().into_plane().unwrap().shape(), (3, 0));
    assert!(z.data.is_empty());
}

#[test]
fn encode_checks_the_shape() {
    let a = NpyArray { shape: vec![2, 2], data: NpyData::F8(vec![0.0; 3]) };
    assert_eq!(encode(&a), Err(Problem::WriteShape(vec![2, 2], 3)));
}

mod prop {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn round_trip_any_shape(shape in proptest::collection::vec(0usize..4, 0..5), seed in any::<u64>()) {
            let n: usize = shape.iter().product();
            let v: Vec<f64> = (0..n).map(|i| (i as f64 + seed as f64).sin()).collect();
            let a = NpyArray { shape, data: NpyData::F8(v) };
            let bytes = encode(&a).unwrap();
            prop_assert_eq!(bytes[..bytes.len() - n * 8].len() % 64, 0);
            prop_assert_eq!(parse(&bytes, "t").unwrap(), a);
        }

        #[test]
        fn garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let mut v = golden!("f8_2x3.npy")[..10].to_vec();
            v.extend_from_slice(&bytes);
            let _ = parse(&v, "t");
            let _ = parse(&bytes, "t");
        }
    }
}
