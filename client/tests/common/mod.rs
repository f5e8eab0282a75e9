//! Shared test helpers: the arms the client is tested on, the learned DMP, a client as
//! lfd-client builds it, and a macro running a generic test on several arms.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::OnceLock;

use lfd_client::{
    ClientSection, JointVector, MotionClient, MotionClientParams, Streamer, StreamerParams,
};
use lfd_config::Config;
use lfd_ik::{IkParams, IkSolver};
use lfd_model::RobotSection;
use lfd_model::{ArmModel, ArmSpec};
use lfd_motion::demo::Demo;
use lfd_motion::learning::{LearnOptions, LearnedModel, learn};
use lfd_motion::obstacle::{AvoidanceParams, Obstacles};
use lfd_motion::rollout::{PoseDmp, PoseTarget};
use nalgebra::Vector3;

/// Streaming lead used throughout (the configured default).
pub const LEAD_TICKS: u64 = 10;

/// An arm the client is tested on.
pub struct Arm<const N: usize> {
    /// Which arm, for messages.
    pub name: &'static str,
    /// The arm model (for the streamer and its two IK solvers).
    pub model: ArmModel<N>,
    /// The streamer's parameters: period, task orientation, workspace, arrival tolerance.
    pub params: StreamerParams,
    /// Where the daemon holds the arm when a test starts.
    pub start_q_rad: JointVector<N>,
    /// A reachable goal.
    pub goal_a_m: [f64; 3],
    /// Another reachable goal, more than 0.1 m from `goal_a_m`.
    pub goal_b_m: [f64; 3],
}

/// Baxter's left arm as lfd-client builds it from the embedded configuration, starting at
/// Baxter's neutral pose; the goals are two of the shipped demonstrations' goals.
pub fn baxter() -> Arm<7> {
    let config = Config::load(None).expect("embedded defaults");
    Arm {
        name: "baxter",
        model: config
            .robot
            .load_model(&config.source)
            .expect("the Baxter model"),
        params: StreamerParams::from_config(&config, learned_model().default_tau_s())
            .expect("the embedded [client]"),
        start_q_rad: JointVector::from([0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0]),
        goal_a_m: [0.70, 0.25, 0.12],
        goal_b_m: [0.78, 0.10, 0.10],
    }
}

/// The UR5 from its URDF (end frame tool0), tool pointing down, starting with the tool down
/// at about (0.49, 0.11, 0.43) m; workspace and goals in front of it.
pub fn ur5() -> Arm<6> {
    let spec = ArmSpec {
        joints: [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ]
        .map(String::from)
        .to_vec(),
        end_frame: "tool0".into(),
        locked_joints: Vec::new(),
        gravity_mps2: Vector3::new(0.0, 0.0, -ArmSpec::STANDARD_GRAVITY_MPS2),
    };
    let urdf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/robots/ur5/ur5.urdf");
    let half_pi = std::f64::consts::FRAC_PI_2;
    Arm {
        name: "ur5",
        model: ArmModel::from_urdf_file(&urdf, &spec).expect("the UR5 model"),
        params: StreamerParams {
            dt_s: 1e-3,
            orientation_rpy_rad: [std::f64::consts::PI, 0.0, -half_pi],
            tau_s: 4.0,
            arrival_tolerance_m: 1e-3,
            arrival_tolerance_rad: 2e-3,
            workspace_min_m: [0.25, -0.4, 0.05],
            workspace_max_m: [0.75, 0.5, 0.7],
        },
        start_q_rad: JointVector::from([0.0, -half_pi, half_pi, -half_pi, -half_pi, 0.0]),
        goal_a_m: [0.50, 0.05, 0.25],
        goal_b_m: [0.58, -0.10, 0.23],
    }
}

/// The model learned (FGMM, the defaults) from the shipped position-only demonstrations,
/// learned once for all tests.
pub fn learned_model() -> &'static LearnedModel {
    static MODEL: OnceLock<LearnedModel> = OnceLock::new();
    MODEL.get_or_init(|| {
        let demos = lfd_config::SHIPPED_DEMOS
            .iter()
            .map(|(name, text)| Demo::parse_csv(name, text))
            .collect::<Result<Vec<_>, _>>()
            .expect("shipped demonstrations");
        learn(&demos, &LearnOptions::default())
            .expect("learning from the shipped demonstrations")
            .model
    })
}

/// The model learned (FGMM, the defaults) from the shipped demonstrations with orientation (a
/// wrist turn during the carry), placed for `arm` by its preset and turned onto its task
/// orientation, learned once per arm for all tests.
pub fn oriented_model<const N: usize>(arm: &Arm<N>) -> &'static LearnedModel {
    static BAXTER: OnceLock<LearnedModel> = OnceLock::new();
    static UR5: OnceLock<LearnedModel> = OnceLock::new();
    let (cell, preset) = match arm.name {
        "baxter" => (&BAXTER, "baxter-left"),
        "ur5" => (&UR5, "ur5"),
        other => panic!("no preset for the test arm {other}"),
    };
    cell.get_or_init(|| {
        let mut client = Config::load_for(None, Some(preset))
            .expect("preset")
            .client()
            .expect("the preset's [client]");
        client.demonstrations.oriented = true;
        client.orientation_rpy_rad = arm.params.orientation_rpy_rad;
        let demos = lfd_client::shipped_demonstrations(&client).expect("oriented demonstrations");
        learn(&demos, &LearnOptions::default())
            .expect("learning from the oriented demonstrations")
            .model
    })
}

/// Room for this many obstacles in the tests' pose generators.
pub const MAX_OBSTACLES: usize = 8;

/// The pose generator of `model` for `arm` (its task orientation), as lfd-client builds it,
/// without obstacles.
pub fn pose_dmp<const N: usize>(arm: &Arm<N>, model: &LearnedModel) -> PoseDmp {
    let target = PoseTarget {
        start_m: None,
        start_orientation: None,
        goal_m: None,
        goal_orientation: None,
        tau_s: Some(arm.params.tau_s),
        task_orientation: arm.params.task_orientation(),
    };
    let obstacles = Obstacles::with_capacity(MAX_OBSTACLES).expect("capacity");
    PoseDmp::new(model, &target, obstacles, AvoidanceParams::default()).expect("a pose DMP")
}

/// A client around a freshly built streamer for `arm`, as lfd-client builds them.
pub fn client<const N: usize>(arm: &Arm<N>) -> MotionClient<N> {
    client_with(arm, learned_model())
}

/// A client streaming `model` for `arm`.
pub fn client_with<const N: usize>(arm: &Arm<N>, model: &LearnedModel) -> MotionClient<N> {
    let ik_goal = IkSolver::new(arm.model.clone(), IkParams::cold_start()).expect("IK");
    let ik = IkSolver::new(arm.model.clone(), IkParams::streaming()).expect("IK");
    let streamer = Streamer::new(
        pose_dmp(arm, model),
        arm.model.clone(),
        ik_goal,
        ik,
        arm.params,
    );
    MotionClient::new(streamer, MotionClientParams::with_lead_ticks(LEAD_TICKS))
}

/// Defines, for each generic test function `f(&Arm<N>)` named after the list of arm
/// constructors, a module `f` with one `#[test]` per arm (`f::baxter`, ...).
#[macro_export]
macro_rules! on_arms {
    ($arms:tt: $($test:ident),+ $(,)?) => {$(
        $crate::on_arms!(@one $arms $test);
    )+};
    (@one [$($arm:ident),+] $test:ident) => {
        mod $test {
            $(
                #[test]
                fn $arm() {
                    super::$test(&$crate::common::$arm());
                }
            )+
        }
    };
}
