//! Collision-mesh reading: STL (binary and ASCII, via `stl_io`) and OBJ (via `tobj`), with
//! exactly-equal vertices merged (as chai3d's `removeDuplicateVertices` does for the exported
//! meshes, whose shared corners are bit-identical).
use ambf_spatial::Vec3;
use std::collections::HashMap;
use std::io::Cursor;
use std::path::Path;

/// A triangle mesh with de-duplicated vertices (unscaled, in the mesh file's frame).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// The distinct vertices, in the mesh file's units and frame.
    pub vertices: Vec<Vec3>,
    /// Triangles as indices into `vertices`, in the file's winding order.
    pub triangles: Vec<[usize; 3]>,
}

/// Why a mesh could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The path is not an existing file.
    #[error("file does not exist")]
    NotFound,
    /// The file exists but could not be read (the I/O error's message).
    #[error("cannot read the file: {0}")]
    Unreadable(String),
    /// The bytes are not a valid STL/OBJ mesh, or it has no triangles or a non-finite vertex.
    #[error("not a mesh: {0}")]
    NotAMesh(String),
}

/// Reads an STL or OBJ file (chosen by extension, case-insensitive; other extensions are tried
/// as STL, then OBJ).
pub fn load_mesh(path: &Path) -> Result<Mesh, MeshError> {
    if !path.exists() {
        return Err(MeshError::NotFound);
    }
    let bytes = crate::input_file::read_input(path).map_err(MeshError::Unreadable)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let mesh = match ext.as_deref() {
        Some("stl") => parse_stl(&bytes)?,
        Some("obj") => parse_obj(&bytes)?,
        _ => parse_stl(&bytes).or_else(|_| parse_obj(&bytes))?,
    };
    if mesh.triangles.is_empty() {
        return Err(MeshError::NotAMesh("the file contains no triangles".into()));
    }
    if mesh
        .vertices
        .iter()
        .any(|v| !v.iter().all(|c| c.is_finite()))
    {
        return Err(MeshError::NotAMesh(
            "a vertex coordinate is NaN or infinite".into(),
        ));
    }
    Ok(mesh)
}

fn is_binary_stl(bytes: &[u8]) -> bool {
    match bytes.get(80..84) {
        Some(&[a, b, c, d]) => {
            let n = u32::from_le_bytes([a, b, c, d]) as u64;
            bytes.len() as u64 == 84 + 50 * n
        }
        _ => false,
    }
}

/// STL, binary or ASCII. A binary file whose 80-byte header happens to start with `solid `
/// (which would make `stl_io` try ASCII) is recognised by its exact size `84 + 50·n`.
pub fn parse_stl(bytes: &[u8]) -> Result<Mesh, MeshError> {
    let binary = is_binary_stl(bytes);
    let starts_ascii = bytes.starts_with(b"solid ");
    if !binary && !starts_ascii {
        return Err(MeshError::NotAMesh(
            "neither an ASCII STL (`solid ...`) nor a binary STL (size 84 + 50·n)".into(),
        ));
    }
    let indexed = if binary && starts_ascii {
        let mut patched = bytes.to_vec();
        if let Some(b) = patched.first_mut() {
            *b = 0;
        }
        stl_io::read_stl(&mut Cursor::new(patched))
    } else {
        stl_io::read_stl(&mut Cursor::new(bytes))
    }
    .map_err(|e| MeshError::NotAMesh(format!("invalid STL: {e}")))?;
    let vertices = indexed
        .vertices
        .iter()
        .map(|v| Vec3::new(v.0[0] as f64, v.0[1] as f64, v.0[2] as f64))
        .collect();
    let triangles = indexed.faces.iter().map(|f| f.vertices).collect();
    Ok(Mesh {
        vertices,
        triangles,
    })
}

/// OBJ (all objects and groups merged, polygons triangulated, positions only).
pub fn parse_obj(bytes: &[u8]) -> Result<Mesh, MeshError> {
    let opts = tobj::LoadOptions {
        single_index: false,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(bytes), &opts, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| MeshError::NotAMesh(format!("invalid OBJ: {e}")))?;
    let mut mesh = Mesh::default();
    let mut index: HashMap<[u64; 3], usize> = HashMap::new();
    for m in &models {
        let pos = &m.mesh.positions;
        let mut map_vertex = |i: u32| -> Result<usize, MeshError> {
            let i = i as usize;
            let p = pos
                .get(3 * i..3 * i + 3)
                .ok_or_else(|| MeshError::NotAMesh("OBJ face index out of range".into()))?;
            let v = Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            let key = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
            Ok(*index.entry(key).or_insert_with(|| {
                mesh.vertices.push(v);
                mesh.vertices.len() - 1
            }))
        };
        let mut tris = Vec::with_capacity(m.mesh.indices.len() / 3);
        for t in m.mesh.indices.chunks_exact(3) {
            tris.push([map_vertex(t[0])?, map_vertex(t[1])?, map_vertex(t[2])?]);
        }
        mesh.triangles.extend(tris);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn garbage_is_not_a_mesh() {
        assert!(matches!(
            parse_stl(b"hello, this is not a mesh at all"),
            Err(MeshError::NotAMesh(_))
        ));
        assert!(parse_stl(b"solid x\n facet nonsense\n").is_err());
        assert!(matches!(
            load_mesh(Path::new("/nonexistent/definitely/not/here.STL")),
            Err(MeshError::NotFound)
        ));
    }

    #[test]
    fn binary_stl_with_solid_header() {
        let mut b = vec![0u8; 84 + 50];
        b[..6].copy_from_slice(b"solid ");
        b[80] = 1;
        let f = |o: usize, v: f32, b: &mut Vec<u8>| b[o..o + 4].copy_from_slice(&v.to_le_bytes());
        f(84 + 24, 1.0, &mut b); // second vertex, x
        f(84 + 40, 1.0, &mut b); // third vertex, y
        let m = parse_stl(&b).unwrap();
        assert_eq!(m.triangles.len(), 1);
        assert_eq!(m.vertices.len(), 3);
    }
}
