//! A limb from a URDF file, against the URDF's own kinematics
//! computed here with 3-D rotations about y, independently of the importer.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_model::{Contact, LimbDescription, Vector};
use nalgebra::{Matrix3, Vector3};

/// A two-link arm moving in the x-z plane: the shoulder 0.5 m above the base
/// (turning about -y, counter-clockwise in the plane), the elbow at the
/// upper arm's end with its frame pitched by -0.3 rad and turning about +y
/// (clockwise), the hand fixed at the forearm's end with 0.4 kg; centres of
/// mass off the axes; an out-of-plane y offset that the plane drops.
const ARM: &str = r#"<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0.12 0 0.01" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0.15 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.045" length="0.3"/></geometry></collision>
  </link>
  <link name="fore">
    <inertial><origin xyz="0.1 0.02 -0.005" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="hand">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0.1 0.5" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="3.1" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0 0" rpy="0 -0.3 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="0.2" effort="1" velocity="1"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
</robot>"#;

fn rot_y(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos())
}

/// World positions of the shoulder, the elbow and the wrist at joint values
/// `theta`, by the URDF's transforms (origin, then the joint's rotation about
/// its axis).
fn urdf_points(theta: [f64; 2]) -> [Vector3<f64>; 3] {
    let shoulder = Vector3::new(0.0, 0.1, 0.5);
    let r1 = rot_y(-theta[0]); // axis -y
    let elbow = shoulder + r1 * Vector3::new(0.3, 0.0, 0.0);
    let r2 = r1 * rot_y(-0.3) * rot_y(theta[1]); // pitch -0.3, axis +y
    let wrist = elbow + r2 * Vector3::new(0.25, 0.0, 0.0);
    [shoulder, elbow, wrist]
}

fn contacts() -> Vec<Contact> {
    vec![Contact { link: 0, distance_m: 0.2 }, Contact { link: 1, distance_m: 0.12 }]
}

#[test]
fn the_chain_has_the_urdf_links_masses_and_centres_of_mass() {
    let limb = LimbDescription::from_urdf(ARM, "base", "hand", contacts(), 0.04).unwrap();
    assert_eq!(limb.name, "test_arm");
    let [upper, fore] = limb.links.as_slice() else { panic!("{limb:?}") };
    assert_abs_diff_eq!(upper.length_m, 0.3, epsilon = 1e-12);
    assert_abs_diff_eq!(fore.length_m, 0.25, epsilon = 1e-12);
    assert_eq!((upper.mass_kg, fore.mass_kg), (2.0, 1.5));
    assert_abs_diff_eq!(upper.com_m, 0.12, epsilon = 1e-12);
    assert_abs_diff_eq!(upper.com_across_m, 0.01, epsilon = 1e-12);
    assert!(
        abs_diff_eq!(fore.com_m, 0.1, epsilon = 1e-12) && (fore.com_across_m + 0.005).abs() < 1e-12,
        "y dropped"
    );
    assert_eq!(upper.radius_m, [0.045; 2], "from the collision cylinder");
    assert_eq!(fore.radius_m, [0.04; 2], "the default");
    assert_eq!(limb.distal_load.as_ref().map(|d| d.mass_kg), Some(0.4));
    assert_eq!(limb.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["shoulder", "elbow"]);
}

#[test]
fn the_models_angles_and_joint_ranges_are_the_urdfs_kinematics() {
    let limb = LimbDescription::from_urdf(ARM, "base", "hand", contacts(), 0.04).unwrap();
    let model = limb.model().unwrap();
    // The model's absolute link angles are the directions, in the x-z
    // plane, from each joint to the next.
    let angles = |theta: [f64; 2]| {
        let [s, e, w] = urdf_points(theta);
        let dir = |a: Vector3<f64>, b: Vector3<f64>| (b.z - a.z).atan2(b.x - a.x);
        [dir(s, e), dir(e, w)]
    };
    for theta in [[0.0, 0.0], [0.7, -1.1], [2.0, 0.1], [1.2, -2.4]] {
        let q = angles(theta);
        // The contact points: along each link from its joint, at its radius
        // below the axis (Eq. 21-22), relative to the shoulder.
        let [s, e, _] = urdf_points(theta);
        let x = model.contact_positions(&Vector::from_row_slice(&q)).unwrap();
        for (i, (joint, c)) in [(s, contacts()[0]), (e, contacts()[1])].into_iter().enumerate() {
            let (u, n) = ((q[i].cos(), q[i].sin()), (-q[i].sin(), q[i].cos()));
            let r = limb.links[i].radius_m[0];
            let expect =
                (joint.x - s.x + c.distance_m * u.0 - r * n.0, joint.z - s.z + c.distance_m * u.1 - r * n.1);
            assert!(
                abs_diff_eq!(x[2 * i], expect.0, epsilon = 1e-12)
                    && abs_diff_eq!(x[2 * i + 1], expect.1, epsilon = 1e-12),
                "{theta:?}"
            );
        }
    }
    // The joint ranges are where the URDF's limits put the model's angles:
    // the shoulder's absolute angle, the elbow's relative one.
    let rel = |theta: [f64; 2]| {
        let q = angles(theta);
        [q[0], q[1] - q[0]]
    };
    // (atan2's angles wrap at pi; the ranges do not.)
    let wrap =
        |a: f64| (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    let close = |a: f64, range: [f64; 2]| wrap(a - range[0]).abs() < 1e-9 || wrap(a - range[1]).abs() < 1e-9;
    let (lo, hi) = ([0.0, -2.5], [3.1, 0.2]);
    assert_eq!(limb.joints[0].range_rad, [0.0, 3.1]);
    assert_abs_diff_eq!(limb.joints[1].range_rad[0], 0.1, epsilon = 1e-12);
    assert_abs_diff_eq!(limb.joints[1].range_rad[1], 2.8, epsilon = 1e-12);
    {
        let (a, b) = (rel(lo), rel(hi));
        for j in 0..2 {
            assert!(
                close(a[j], limb.joints[j].range_rad),
                "joint {j}: {} not an end of {:?}",
                a[j],
                limb.joints[j].range_rad
            );
            assert!(
                close(b[j], limb.joints[j].range_rad),
                "joint {j}: {} not an end of {:?}",
                b[j],
                limb.joints[j].range_rad
            );
        }
    }
}

#[test]
fn what_is_not_a_planar_chain_is_an_error_naming_it() {
    let e = |xml: &str, tip: &str| {
        LimbDescription::from_urdf(xml, "base", tip, contacts(), 0.04).unwrap_err().to_string()
    };
    assert!(e("<robot", "hand").contains("urdf"));
    assert!(e(ARM, "wing").contains("wing"));
    assert!(e(&ARM.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 1"/>"#), "hand").contains("elbow"));
    assert!(e(&ARM.replace(r#"rpy="0 -0.3 0""#, r#"rpy="0.2 -0.3 0""#), "hand").contains("elbow"));
    assert!(
        e(
            &ARM.replace(
                r#"<joint name="elbow" type="revolute">"#,
                r#"<joint name="elbow" type="prismatic">"#
            ),
            "hand"
        )
        .contains("elbow")
    );
    // Only the upper arm and the elbow as its end: one link, so the two
    // contacts do not fit.
    assert!(LimbDescription::from_urdf(ARM, "base", "fore", contacts(), 0.04).is_err());
    let one =
        LimbDescription::from_urdf(ARM, "base", "fore", vec![Contact { link: 0, distance_m: 0.2 }], 0.04)
            .unwrap();
    assert_eq!(one.links.len(), 1);
    assert_eq!(one.distal_load.as_ref().map(|d| d.mass_kg), Some(1.5), "the forearm hangs from the elbow");
}
