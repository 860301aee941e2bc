//! Loading a model from a file of any supported format, told by its extension: the one place
//! the CLI, scenario files and Python choose between the ADF and URDF readers.
use crate::{Model, ModelError, UrdfOptions};
use ambf_description::{InertiaMode, LoadOptions, SourceLoc};
use std::path::Path;

/// Whether `path` names a URDF file (extension `.urdf`, any case); anything else is read as
/// an ADF file.
pub fn is_urdf(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

impl Model {
    /// Loads an ADF (YAML) or a URDF file (`.urdf`) and builds its model. `opts.gravity`
    /// overrides the file's gravity in both formats; `opts.inertia` chooses how an ADF body
    /// without `inertia` gets one (a URDF link carries its own, so [`InertiaMode::Mesh`] is an
    /// error there).
    pub fn from_file(path: &Path, opts: &LoadOptions) -> Result<Model, ModelError> {
        let at_file = |message: String| {
            let loc = SourceLoc {
                file: path.to_path_buf(),
                line: 0,
                column: 0,
            };
            ModelError::new(&loc, "", message)
        };
        if !path.exists() {
            return Err(at_file("no such model file".to_string()));
        }
        if is_urdf(path) {
            if opts.inertia == InertiaMode::Mesh {
                return Err(at_file(
                    "the mesh inertia applies to ADF files only (URDF links give their <inertial>)"
                        .to_string(),
                ));
            }
            return Model::from_urdf(
                path,
                &UrdfOptions {
                    gravity: opts.gravity,
                },
            );
        }
        Model::from_adf(path, opts)
    }
}
