//! Mesh path resolution (docs/adf.md §2): `<dir of ADF>/<model low resolution path>/<body low
//! resolution path (or body high resolution path)>/<collision mesh or mesh>`. Each step applies
//! only while the path so far is relative, so an absolute path at any level stops the
//! resolution (that is exactly `Path::join`'s rule). File names may contain spaces.
use std::path::{Path, PathBuf};

/// Resolves `file` against the body folder, the model folder and the ADF's folder, innermost
/// first, stopping at the first absolute path. Empty components are skipped.
pub fn resolve_mesh_path(
    adf_path: &Path,
    model_dir: Option<&str>,
    body_dir: Option<&str>,
    file: &str,
) -> PathBuf {
    let adf_dir = adf_path.parent().unwrap_or_else(|| Path::new(""));
    let mut out = adf_dir.to_path_buf();
    for part in [model_dir, body_dir, Some(file)].into_iter().flatten() {
        if !part.is_empty() {
            out = out.join(part);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_chain() {
        let p = resolve_mesh_path(
            Path::new("/a/models/m.yaml"),
            Some("./meshes/mtm/low_res/"),
            None,
            "OutPitch Shoulder.STL",
        );
        assert_eq!(
            p,
            Path::new("/a/models/./meshes/mtm/low_res/OutPitch Shoulder.STL")
        );
    }

    #[test]
    fn absolute_stops_resolution() {
        let p = resolve_mesh_path(
            Path::new("/a/m.yaml"),
            Some("low"),
            Some("/abs/dir"),
            "x.STL",
        );
        assert_eq!(p, Path::new("/abs/dir/x.STL"));
        let p = resolve_mesh_path(Path::new("/a/m.yaml"), Some("low"), Some("b"), "/abs/x.STL");
        assert_eq!(p, Path::new("/abs/x.STL"));
        let p = resolve_mesh_path(Path::new("/a/m.yaml"), Some("/m"), Some("b"), "x.STL");
        assert_eq!(p, Path::new("/m/b/x.STL"));
        let p = resolve_mesh_path(Path::new("m.yaml"), None, Some(""), "x.STL");
        assert_eq!(p, Path::new("x.STL"));
    }
}
