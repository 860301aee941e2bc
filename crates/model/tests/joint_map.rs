//! Matching a peer's joint list to the model by name ([`JointMap`]).
use ambf_model::JointMap;
use ambf_test_support::models::shipped;

/// The MTM's joints in the order the real AMBF 2.0 publishes them (the column order of a
/// recording of its `/ambf/env/mtm/TopPanel/State`), which is not the kinematic order.
const MTM_AMBF_ORDER: [&str; 7] = [
    "ArmParallel-BottomArm",
    "BottomArm-WristPlatform",
    "OutPitchShoulder-ArmParallel",
    "TopPanel-OutPitchShoulder",
    "WristPitch-WristYaw",
    "WristPlatform-WristPitch",
    "WristYaw-WristRoll",
];

#[test]
fn ambf_order_of_the_mtm_is_the_one_ambf_publishes() {
    let m = shipped("mtm");
    let map = JointMap::ambf(&m).unwrap();
    assert_eq!(map.names(), MTM_AMBF_ORDER);
    assert_eq!(m.ambf_root, "TopPanel");
    // The two passive parallelogram joints are carried by no slot.
    let unmapped: Vec<&str> = map
        .unmapped()
        .iter()
        .map(|&k| m.joints[k + 1].name.as_str())
        .collect();
    assert_eq!(
        unmapped,
        ["ArmParallel-ArmParallel1", "ArmParallel1-ArmFront"]
    );
}

#[test]
fn values_travel_by_name_both_ways() {
    let m = shipped("kuka");
    let mut names: Vec<String> = m.joint_names().map(str::to_string).collect();
    names.reverse();
    let map = JointMap::new(&m, &names, &[]).unwrap();
    // Peer slot k carries the value 10 k; in model order joint j is slot n − 1 − j.
    let peer: Vec<f32> = (0..7).map(|k| 10.0 * k as f32).collect();
    let mut model = vec![f64::NAN; 7];
    map.to_model(&peer, &mut model);
    for (j, v) in model.iter().enumerate() {
        assert_eq!(*v, 10.0 * (6 - j) as f64);
    }
    let back: Vec<f64> = map.gather(&model).map(Option::unwrap).collect();
    let peer64: Vec<f64> = peer.iter().map(|&x| f64::from(x)).collect();
    assert_eq!(back, peer64);
    assert!(map.matches(&names));
    assert!(!map.matches(&names[1..]));
}

#[test]
fn unknown_repeated_and_missing_names_are_refused_by_name() {
    let m = shipped("kuka");
    let err = JointMap::new(&m, &["base-link1", "base-link1", "elbow"], &[0, 1]).unwrap_err();
    assert_eq!(err.unknown, ["elbow"]);
    assert_eq!(err.repeated, ["base-link1"]);
    assert_eq!(err.missing, ["link1-link2"]);
    let text = err.to_string();
    for needle in ["elbow", "twice: base-link1", "link1-link2"] {
        assert!(text.contains(needle), "{text}");
    }
    // The file's spellings are accepted: the YAML identifier.
    assert!(JointMap::new(&m, &["JOINT base-link1"], &[0]).is_ok());
}

#[test]
fn a_loop_closing_joint_is_a_slot_without_a_coordinate() {
    let m = shipped("mtm");
    let closure = m.loops[0].name.clone();
    let names = vec![closure.clone(), "ArmParallel-BottomArm".to_string()];
    let map = JointMap::new(&m, &names, &[]).unwrap();
    assert_eq!(map.slots()[0], None);
    let tau = vec![1.0; m.nv];
    let out: Vec<Option<f64>> = map.gather(&tau).collect();
    assert_eq!(out, [None, Some(1.0)]);
}
