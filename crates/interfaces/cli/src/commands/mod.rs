pub mod bench;
pub mod check;
pub mod dynamics;
pub mod eval;
pub mod excite;
pub mod export;
pub mod identify;
pub mod ik;
pub mod inspect;
pub mod run;
pub mod serve;

/// A ROS node for a command: `--master` or `$ROS_MASTER_URI`, with Ctrl-C and SIGTERM left
/// to the loop (which leaves the robot safe). Returns the node and the master's URI.
pub fn ros_node(master: Option<&str>, name: &str) -> Result<(ambf_force_ros::Ros, String), String> {
    let master = master
        .map(str::to_string)
        .unwrap_or_else(ambf_force_ros::master_uri_from_env);
    let ros = ambf_force_ros::Ros::connect(&master, name).map_err(|e| e.to_string())?;
    ros.handle_signals();
    Ok((ros, master))
}
