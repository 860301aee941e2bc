//! Files that are not regular files, or too large, are refused before they are read
//! (`inspect /dev/zero` used to never return).
use ambf_description::{load_adf, load_urdf, mesh::load_mesh, LoadOptions};
use std::path::Path;

#[test]
fn devices_and_directories_are_refused() {
    for p in ["/dev/zero", "/dev/null"] {
        let e = load_adf(Path::new(p), &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(p) && e.contains("not a regular file"), "{e}");
        let e = load_urdf(Path::new(p)).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
    let dir = std::env::temp_dir();
    let e = load_adf(&dir, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("it is a directory"), "{e}");
    let e = load_mesh(&dir).unwrap_err().to_string();
    assert!(e.contains("it is a directory"), "{e}");
    let e = load_mesh(Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
}

#[test]
fn binary_text_is_named_as_such() {
    let p = std::env::temp_dir().join(format!("ambf-binary-{}.yaml", std::process::id()));
    std::fs::write(&p, b"bodies: []\nbody\xff\xfe\x00").unwrap();
    let e = load_adf(&p, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    std::fs::remove_file(&p).unwrap();
    assert!(
        e.contains("not UTF-8 text") && e.contains("line 2, column 5 (offset 15)"),
        "{e}"
    );
}
