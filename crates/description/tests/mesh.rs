//! Mesh reading (STL binary / ASCII, OBJ) and the mesh-volume inertia option.
mod common;
use ambf_description::mesh::load_mesh;
use ambf_description::{load_adf_str, ComSource, InertiaMode, InertiaSource, LoadOptions};
use ambf_spatial::Vec3;
use std::fmt::Write as _;
use std::path::PathBuf;

const TRIS: [[usize; 3]; 12] = [
    [0, 2, 1],
    [1, 2, 3],
    [4, 5, 6],
    [5, 7, 6],
    [0, 1, 4],
    [1, 5, 4],
    [2, 6, 3],
    [3, 6, 7],
    [0, 4, 2],
    [2, 4, 6],
    [1, 3, 5],
    [3, 7, 5],
];

/// Corners of the box [0,a]×[0,b]×[0,c] + off (vertex i: bit 0 → x, bit 1 → y, bit 2 → z).
fn corners(a: f32, b: f32, c: f32, off: [f32; 3]) -> Vec<[f32; 3]> {
    (0..8)
        .map(|i| {
            [
                off[0] + if i & 1 != 0 { a } else { 0.0 },
                off[1] + if i & 2 != 0 { b } else { 0.0 },
                off[2] + if i & 4 != 0 { c } else { 0.0 },
            ]
        })
        .collect()
}

fn binary_stl(v: &[[f32; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend((TRIS.len() as u32).to_le_bytes());
    for t in TRIS {
        out.extend([0u8; 12]); // normal (unused)
        for &i in &t {
            for c in v[i] {
                out.extend(c.to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

fn ascii_stl(v: &[[f32; 3]]) -> String {
    let mut s = String::from("solid cube\n");
    for t in TRIS {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for &i in &t {
            let p = v[i];
            writeln!(s, "      vertex {:e} {:e} {:e}", p[0], p[1], p[2]).unwrap();
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid cube\n");
    s
}

fn obj(v: &[[f32; 3]]) -> String {
    let mut s = String::from("# cube\no cube\n");
    for p in v {
        writeln!(s, "v {:e} {:e} {:e}", p[0], p[1], p[2]).unwrap();
    }
    for t in TRIS {
        writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    s
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ambf-desc-mesh-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sorted(mut v: Vec<Vec3>) -> Vec<Vec3> {
    v.sort_by(|a, b| a.as_slice().partial_cmp(b.as_slice()).unwrap());
    v
}

#[test]
fn stl_binary_ascii_and_obj_give_the_same_vertices() {
    let d = temp_dir("formats");
    let v = corners(0.1, 0.25, 0.5, [0.3, -0.2, 1.0]);
    std::fs::write(d.join("cube.STL"), binary_stl(&v)).unwrap();
    std::fs::write(d.join("cube_ascii.stl"), ascii_stl(&v)).unwrap();
    std::fs::write(d.join("cube.obj"), obj(&v)).unwrap();
    let want = sorted(
        v.iter()
            .map(|p| Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect(),
    );
    for f in ["cube.STL", "cube_ascii.stl", "cube.obj"] {
        let m = load_mesh(&d.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(m.vertices.len(), 8, "{f}: duplicates must be merged");
        assert_eq!(m.triangles.len(), 12, "{f}");
        assert_eq!(sorted(m.vertices.clone()), want, "{f}");
    }
    std::fs::remove_dir_all(&d).ok();
}

fn body_yaml(mesh: &str, extra: &str) -> String {
    format!(
        "bodies: [BODY box]\njoints: []\nBODY box:\n  name: box\n  mass: 2.0\n  mesh: {mesh}\n{extra}"
    )
}

#[test]
fn mesh_volume_inertia_of_a_box_is_analytic() {
    let d = temp_dir("volume");
    // Dyadic sizes so the f32 file holds them exactly.
    let (a, b, c) = (0.125f32, 0.25f32, 0.5f32);
    std::fs::write(
        d.join("box one.STL"),
        binary_stl(&corners(a, b, c, [0.375, -0.25, 1.0])),
    )
    .unwrap();
    let (a, b, c) = (a as f64, b as f64, c as f64);
    let m = 2.0;
    let opts = LoadOptions {
        inertia: InertiaMode::Mesh,
        gravity: None,
    };
    let path = d.join("box.yaml");
    let centre = Vec3::new(0.375 + a / 2.0, -0.25 + b / 2.0, 1.0 + c / 2.0);
    let want = Vec3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (m / 12.0);

    // No inertial offset: the COM is the volume centroid.
    let model = load_adf_str(&body_yaml("box one.STL", ""), &path, &opts).unwrap();
    let body = &model.bodies[0];
    assert_eq!(body.inertia_source, InertiaSource::MeshVolume);
    assert_eq!(body.com_source, ComSource::MeshVolume);
    assert!((body.inertial_offset.trans - centre).norm() < 1e-14);
    for k in 0..3 {
        assert!(
            (body.inertia[(k, k)] - want[k]).abs() < 1e-9 * want.max(),
            "{}",
            body.inertia
        );
    }
    assert!(body.inertia.abs().max() - want.max() < 1e-9);
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);

    // A given, rotated inertial offset at the centroid: the tensor is expressed in its axes.
    let extra = format!(
        "  inertial offset:\n    position: {{x: {}, y: {}, z: {}}}\n    orientation: {{r: 0, p: 0, y: 1.5707963267948966}}\n",
        centre.x, centre.y, centre.z
    );
    let model = load_adf_str(&body_yaml("box one.STL", &extra), &path, &opts).unwrap();
    let i = model.bodies[0].inertia;
    assert!(
        (i[(0, 0)] - want[1]).abs() < 1e-9 && (i[(1, 1)] - want[0]).abs() < 1e-9,
        "{i}"
    );
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);

    // A given COM 1 cm off the centroid: parallel-axis shift and a warning.
    let extra = format!(
        "  inertial offset: {{position: {{x: {}, y: {}, z: {}}}}}\n",
        centre.x,
        centre.y,
        centre.z + 0.01
    );
    let model = load_adf_str(&body_yaml("box one.STL", &extra), &path, &opts).unwrap();
    let i = model.bodies[0].inertia;
    assert!((i[(0, 0)] - (want[0] + m * 1e-4)).abs() < 1e-9, "{i}");
    assert!((i[(2, 2)] - want[2]).abs() < 1e-9, "{i}");
    assert_eq!(model.warnings.len(), 1);
    assert!(model.warnings[0]
        .message
        .contains("mm from the given inertial offset"));
    assert_eq!(model.warnings[0].object, "BODY box");

    // The AMBF estimate for comparison: the AABB box grown by the default margin, each face then
    // on the GImpact BVH's 16-bit grid (steps of (extent + 2 m)/65535, under 4e-5 m here).
    let model = load_adf_str(
        &body_yaml("box one.STL", ""),
        &path,
        &LoadOptions::default(),
    )
    .unwrap();
    let body = &model.bodies[0];
    assert_eq!(body.inertia_source, InertiaSource::AmbfEstimate);
    assert_eq!(body.com_source, ComSource::VertexMean);
    let l = Vec3::new(a, b, c).add_scalar(0.002);
    let est = |l: Vec3| {
        Vec3::new(
            l.y * l.y + l.z * l.z,
            l.x * l.x + l.z * l.z,
            l.x * l.x + l.y * l.y,
        ) * (m / 12.0)
    };
    let (lo, hi) = (est(l.add_scalar(-4e-5)), est(l.add_scalar(4e-5)));
    let i = body.inertia.diagonal();
    assert!(
        (0..3).all(|k| lo[k] < i[k] && i[k] < hi[k]),
        "{i} not in [{lo}, {hi}]"
    );
    assert!((i - est(l)).norm() > 0.0, "quantised");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn open_mesh_falls_back_to_the_ambf_estimate() {
    let d = temp_dir("open");
    let v = corners(0.1, 0.2, 0.3, [0.0; 3]);
    let mut bytes = binary_stl(&v);
    // Drop the last triangle: not closed any more.
    bytes.truncate(bytes.len() - 50);
    bytes[80..84].copy_from_slice(&11u32.to_le_bytes());
    std::fs::write(d.join("open.stl"), bytes).unwrap();
    let opts = LoadOptions {
        inertia: InertiaMode::Mesh,
        gravity: None,
    };
    let model = load_adf_str(&body_yaml("open.stl", ""), &d.join("m.yaml"), &opts).unwrap();
    assert_eq!(model.bodies[0].inertia_source, InertiaSource::AmbfEstimate);
    assert_eq!(model.bodies[0].com_source, ComSource::VertexMean);
    assert_eq!(model.warnings.len(), 1, "{:?}", model.warnings);
    assert!(model.warnings[0].message.contains("not closed"));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn shipped_models_in_mesh_mode() {
    // Every shipped model loads in mesh mode; bodies whose meshes are closed get a symmetric
    // positive-definite tensor.
    let opts = LoadOptions {
        inertia: InertiaMode::Mesh,
        gravity: None,
    };
    for f in common::MODELS {
        let model = ambf_description::load_adf(&common::model_path(f), &opts).unwrap();
        for b in model
            .bodies
            .iter()
            .filter(|b| b.inertia_source == InertiaSource::MeshVolume)
        {
            let i = b.inertia;
            assert!((i - i.transpose()).abs().max() < 1e-15);
            let e = i.symmetric_eigenvalues();
            assert!(e.min() > 0.0, "{f} {}: {e}", b.id);
        }
    }
}
