//! Generates `$OUT_DIR/messages.rs`: one Rust module per ROS package under `msg/`, one struct
//! per `.msg` file, each implementing `roslibrust::RosMessageType` with the ROS 1 MD5 sum and
//! the full definition that roslibrust's codegen computes from the files.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR")?).join("msg");
    let (source, inputs) =
        roslibrust_codegen::find_and_generate_ros_messages_without_ros_package_path(vec![
            root.clone()
        ])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?).join("messages.rs");
    std::fs::write(out, source.to_string())?;
    // The generator reports the .msg files it read; a new file or package.xml is seen
    // through the folder itself.
    println!("cargo:rerun-if-changed={}", root.display());
    for path in inputs {
        println!("cargo:rerun-if-changed={}", path.display());
    }
    println!("cargo:rerun-if-changed=build.rs");
    Ok(())
}
