//! The pick-and-place demonstrations shipped with lfd (recorded in Baxter's base frame),
//! placed where the configured robot can do them: the one place both lfd-client and
//! `lfdctl learn` read them from.

use crate::ClientConfig;
use lfd_motion::MotionError;
use lfd_motion::demo::Demo;

/// The shipped demonstrations `[client.demonstrations]` selects, each sample moved by its
/// placement. A placement that moves nothing (Baxter's left arm) leaves the positions bit for
/// bit as recorded, so the Table II figures of the recorded frame stay exact; orientations are
/// placed onto `client.orientation_rpy_rad`.
pub fn shipped_demonstrations(client: &ClientConfig) -> Result<Vec<Demo>, MotionError> {
    let placement = &client.demonstrations;
    let dir = placement.shipped_dir();
    placement
        .shipped_texts()
        .iter()
        .map(|(name, text)| {
            let demo = Demo::parse_csv(&format!("{dir}/{name}"), text)?;
            let moves = !placement.moves_nothing();
            demo.placed(
                |p| if moves { placement.place(p) } else { p },
                |q| placement.place_orientation(q, client.orientation_rpy_rad),
            )
            .ok_or(MotionError::InvalidParam {
                field: "shipped demonstration axes",
                value: demo.axes.len() as f64,
                allowed: "exactly x, y, z",
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ClientSection, DemonstrationPlacement};
    use lfd_config::Config;
    use lfd_motion::quaternion::angular_distance_rad;
    use nalgebra::{UnitQuaternion, Vector3};

    fn client(preset: &str, oriented: bool) -> ClientConfig {
        let mut c = Config::load_for(None, Some(preset))
            .unwrap()
            .client()
            .unwrap();
        c.demonstrations.oriented = oriented;
        c
    }

    fn start(d: &Demo) -> [f64; 3] {
        [0, 1, 2].map(|a| d.positions[a][0])
    }

    #[test]
    fn shipped_demos_are_placed_for_the_robot() {
        let mut recorded = client("baxter-left", false);
        recorded.demonstrations = DemonstrationPlacement::IDENTITY;
        let recorded = shipped_demonstrations(&recorded).unwrap();
        // Baxter's left arm: the recording itself, bit for bit.
        assert_eq!(
            shipped_demonstrations(&client("baxter-left", false)).unwrap(),
            recorded
        );
        // The right arm: mirrored in y about the arms' symmetry plane.
        let mirrored = shipped_demonstrations(&client("baxter-right", false)).unwrap();
        for (m, r) in mirrored.iter().zip(&recorded) {
            for k in 0..r.t_s.len() {
                assert_eq!(m.positions[0][k], r.positions[0][k]);
                assert!((m.positions[1][k] + r.positions[1][k]).abs() < 1e-12);
            }
        }
        let ur5 = client("ur5", false);
        let placed = shipped_demonstrations(&ur5).unwrap();
        assert_eq!(
            start(&placed[0]),
            ur5.demonstrations.place(start(&recorded[0]))
        );
    }

    /// The demonstrated wrist turn, as a rotation away from the task orientation `task`.
    fn turn(d: &Demo, k: usize, task: &UnitQuaternion<f64>) -> Vector3<f64> {
        (d.orientations.as_ref().unwrap()[k] * task.inverse()).scaled_axis()
    }

    #[test]
    fn oriented_demos_turn_the_wrist_about_the_vertical_on_every_robot() {
        let left = client("baxter-left", true);
        let recorded = shipped_demonstrations(&left).unwrap();
        let [r, p, y] = left.orientation_rpy_rad;
        let down = UnitQuaternion::from_euler_angles(r, p, y);
        let last = recorded[0].t_s.len() - 1;
        let turned = turn(&recorded[0], last, &down);
        // About 75° about +z, a sense the right arm's mirror image reverses.
        assert!((turned.z - 75f64.to_radians()).abs() < 0.05, "{turned}");
        assert!(turned.xy().norm() < 0.01);
        let right = client("baxter-right", true);
        let mirrored = shipped_demonstrations(&right).unwrap();
        let m = turn(&mirrored[0], last, &down);
        assert!((m.z + turned.z).abs() < 1e-9 && m.xy().norm() < 0.01, "{m}");
        // A robot with another task orientation gets the same turn applied to its own.
        for preset in ["panda", "ur5"] {
            let c = client(preset, true);
            let [r, p, y] = c.orientation_rpy_rad;
            let task = UnitQuaternion::from_euler_angles(r, p, y);
            let d = shipped_demonstrations(&c).unwrap();
            let first = d[0].orientations.as_ref().unwrap()[0];
            assert!(angular_distance_rad(&first, &task) < 0.01, "{preset}");
            let t = turn(&d[0], last, &task);
            assert!((t - turned).norm() < 1e-9, "{preset}: {t} vs {turned}");
        }
    }
}
