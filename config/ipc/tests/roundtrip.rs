//! Two nodes in one process (unique prefix per test): every message round-trips unchanged, and
//! every request and its response through a request-response service; a mismatched type on the
//! same service is refused with the clear error; a second publisher on
//! `command` is refused; a killed publisher's resources are cleaned up so it can be replaced.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use lfd_ipc::iceoryx2::prelude::ZeroCopySend;
use lfd_ipc::*;

fn names(tag: &str) -> ServiceNames {
    ServiceNames::new(&unique_prefix(tag)).unwrap()
}

/// A small deterministic PRNG (splitmix64) to fill messages with varied values.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
    }
    fn joints(&mut self) -> JointArray {
        core::array::from_fn(|_| self.f64())
    }
    fn summary(&mut self) -> LatencySummary {
        LatencySummary {
            count: self.next_u64(),
            p50_ns: self.next_u64(),
            p90_ns: self.next_u64(),
            p99_ns: self.next_u64(),
            p999_ns: self.next_u64(),
            p9999_ns: self.next_u64(),
            max_ns: self.next_u64(),
        }
    }
}

fn round_trip<T: Message + PartialEq>(names: &ServiceNames, messages: &[T]) {
    let node_a = create_node::<IpcService>("ipc_test_a").unwrap();
    let node_b = create_node::<IpcService>("ipc_test_b").unwrap();
    let subscriber = open_subscriber::<IpcService, T>(&node_b, names).unwrap();
    let publisher = open_publisher::<IpcService, T>(&node_a, names).unwrap();
    assert_eq!(publisher.subscriber_count(), 1);
    assert_eq!(subscriber.publisher_count(), 1);
    for msg in messages {
        assert_eq!(publisher.publish(msg).unwrap(), 1);
        let got = subscriber.receive().unwrap().expect("message delivered");
        assert_eq!(&got, msg);
    }
    assert_eq!(subscriber.receive().unwrap(), None);
}

#[test]
fn every_message_round_trips() {
    let mut rng = SplitMix64(42);
    let n = names("rt");
    let states: Vec<PlantState> = (0..5)
        .map(|i| PlantState {
            flags: (PlantFlags::BRAKING | PlantFlags::FREE_RUNNING).0,
            seq: i + 1,
            tick: 100 + i,
            command_seq: i,
            command_tick: 99 + i,
            command_sent_at_ns: rng.next_u64(),
            sim_time_ns: rng.next_u64(),
            stamp_ns: monotonic_now_ns(),
            commands_rejected: i,
            q_rad: rng.joints(),
            qdot_rad_s: rng.joints(),
            tau_nm: rng.joints(),
            ..Default::default()
        })
        .collect();
    round_trip(&n, &states);

    let commands: Vec<TorqueCommand> = (0..3)
        .map(|i| TorqueCommand {
            flags: CommandFlags::BRAKE.0,
            seq: i + 1,
            tick: i,
            sent_at_ns: rng.next_u64(),
            tau_nm: rng.joints(),
            ..Default::default()
        })
        .collect();
    round_trip(&n, &commands);

    let setpoints: Vec<Setpoint> = (0..3)
        .map(|i| Setpoint {
            flags: SetpointFlags::START.0,
            seq: i + 1,
            tick: 10 + i,
            client_stamp_ns: rng.next_u64(),
            motion_id: 7,
            q_d_rad: rng.joints(),
            qdot_d_rad_s: rng.joints(),
            qddot_d_rad_s2: rng.joints(),
            ..Default::default()
        })
        .collect();
    round_trip(&n, &setpoints);

    round_trip(
        &n,
        &[ArmState {
            daemon_state: DaemonState::Tracking.code(),
            seq: 1,
            tick: 2,
            stamp_ns: 3,
            q_rad: rng.joints(),
            qdot_rad_s: rng.joints(),
            tau_nm: rng.joints(),
            ..Default::default()
        }],
    );
    round_trip(
        &n,
        &[DaemonStatus {
            state: DaemonState::SafeStop.code(),
            fault: FaultReason::PlantLost.code(),
            last_setpoint_reject: SetpointRejectReason::Stale.code(),
            seq: 9,
            stamp_ns: 10,
            ticks: 11,
            uptime_ns: 12,
            deadline_misses: 13,
            overruns: 14,
            setpoints_received: 15,
            setpoints_rejected: 16,
            faults: 17,
            wake_error: rng.summary(),
            compute: rng.summary(),
            plant_rtt: rng.summary(),
            period: rng.summary(),
            setpoint_age: rng.summary(),
            ..Default::default()
        }],
    );
}

/// One request-response exchange per request: the server sees the request unchanged, the client
/// gets exactly the response sent for it.
fn exchange<Req>(names: &ServiceNames, requests: &[(Req, Req::Response)])
where
    Req: RequestMessage + PartialEq,
    Req::Response: PartialEq,
{
    let node_a = create_node::<IpcService>("ipc_test_a").unwrap();
    let node_b = create_node::<IpcService>("ipc_test_b").unwrap();
    let server = open_server::<IpcService, Req>(&node_b, names).unwrap();
    let client = open_client::<IpcService, Req>(&node_a, names).unwrap();
    assert_eq!(client.server_count(), 1);
    assert_eq!(server.client_count(), 1);
    for (req, resp) in requests {
        let pending = client.send(req).unwrap();
        assert_eq!(pending.server_connections(), 1);
        assert_eq!(pending.receive().unwrap(), None);
        let active = server.receive().unwrap().expect("request delivered");
        assert_eq!(active.request(), req);
        assert!(active.is_connected());
        active.respond(resp).unwrap();
        let got = pending.receive().unwrap().expect("response delivered");
        assert_eq!(&got, resp);
        assert_eq!(pending.receive().unwrap(), None);
    }
    assert!(server.receive().unwrap().is_none());
}

#[test]
fn every_request_and_response_round_trips() {
    let n = names("rr");
    exchange(
        &n,
        &[
            (
                GoalRequest {
                    flags: GoalFlags::HAS_TAU.0,
                    stamp_ns: 1,
                    xyz_m: [0.6, 0.2, 0.1],
                    tau_s: 2.0,
                    ..Default::default()
                },
                GoalReply::new(GoalReplyReason::Accepted, 2),
            ),
            (
                GoalRequest::default(),
                GoalReply::new(GoalReplyReason::OutsideWorkspace, 3),
            ),
        ],
    );
    exchange(
        &n,
        &[(
            ControlRequest::new(ControlCommand::StatsReset, 1),
            ControlReply::new(
                ControlReplyReason::CauseStillPresent,
                DaemonState::SafeStop,
                FaultReason::SetpointLost,
                2,
            ),
        )],
    );
}

#[test]
fn answers_go_to_the_client_that_asked_even_out_of_order() {
    let n = names("rr_order");
    let node = create_node::<IpcService>("ipc_test").unwrap();
    let server = open_server::<IpcService, ControlRequest>(&node, &n).unwrap();
    let client_a = open_client::<IpcService, ControlRequest>(&node, &n).unwrap();
    let client_b = open_client::<IpcService, ControlRequest>(&node, &n).unwrap();
    let pending_a = client_a
        .send(&ControlRequest::new(ControlCommand::Reset, 1))
        .unwrap();
    let pending_b = client_b
        .send(&ControlRequest::new(ControlCommand::Stop, 2))
        .unwrap();
    let first = server.receive().unwrap().unwrap();
    let second = server.receive().unwrap().unwrap();
    let reply = |reason| ControlReply::new(reason, DaemonState::Holding, FaultReason::None, 3);
    // Held, then answered in the opposite order (lfdd's supervisor answers when its loop has
    // handled a request).
    second
        .respond(&reply(ControlReplyReason::CauseStillPresent))
        .unwrap();
    first.respond(&reply(ControlReplyReason::Done)).unwrap();
    assert_eq!(
        pending_a.receive().unwrap().unwrap().reason(),
        Ok(ControlReplyReason::Done)
    );
    assert_eq!(
        pending_b.receive().unwrap().unwrap().reason(),
        Ok(ControlReplyReason::CauseStillPresent)
    );
}

#[test]
fn a_request_without_a_server_reaches_nobody_and_a_dropped_request_disconnects() {
    let n = names("rr_none");
    let node = create_node::<IpcService>("ipc_test").unwrap();
    let client = open_client::<IpcService, GoalRequest>(&node, &n).unwrap();
    assert_eq!(client.server_count(), 0);
    let pending = client.send(&GoalRequest::default()).unwrap();
    assert_eq!(pending.server_connections(), 0);
    assert_eq!(pending.receive().unwrap(), None);
    drop(pending);

    let server = open_server::<IpcService, GoalRequest>(&node, &n).unwrap();
    assert!(
        server.receive().unwrap().is_none(),
        "not kept for a later server"
    );
    let pending = client.send(&GoalRequest::default()).unwrap();
    assert_eq!(pending.server_connections(), 1);
    drop(server.receive().unwrap().expect("delivered"));
    assert_eq!(pending.receive().unwrap(), None);
    assert!(
        !pending.is_connected(),
        "unanswered and dropped: no answer will come"
    );
}

#[test]
fn a_wrong_request_version_is_dropped_unanswered() {
    let n = names("rr_ver");
    let node = create_node::<IpcService>("ipc_test").unwrap();
    let server = open_server::<IpcService, ControlRequest>(&node, &n).unwrap();
    let client = open_client::<IpcService, ControlRequest>(&node, &n).unwrap();
    let pending = client
        .send(&ControlRequest {
            version: MESSAGE_VERSION + 1,
            ..ControlRequest::new(ControlCommand::Reset, 0)
        })
        .unwrap();
    let err = server.receive().unwrap_err();
    assert!(
        matches!(err, IpcError::VersionMismatch { received, .. } if received == MESSAGE_VERSION + 1)
    );
    assert!(server.receive().unwrap().is_none());
    assert!(!pending.is_connected());
}

/// What a `ControlRequest` of a future message version looks like to this build.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::ControlRequest@v4")]
struct ControlRequestV3 {
    version: u32,
    command: u32,
}

impl RequestMessage for ControlRequestV3 {
    type Response = ControlReply;
    const SERVICE: Topic = Topic::Control;
    const QOS: RequestResponseQos = ControlRequest::QOS;
    fn version(&self) -> u32 {
        self.version
    }
}

#[test]
fn a_request_response_peer_with_another_message_version_is_refused() {
    let n = names("rr_mismatch");
    let node_a = create_node::<IpcService>("ipc_test_daemon").unwrap();
    let node_b = create_node::<IpcService>("ipc_test_ctl").unwrap();
    let _server = open_server::<IpcService, ControlRequest>(&node_a, &n).unwrap();
    let err = open_client::<IpcService, ControlRequestV3>(&node_b, &n).unwrap_err();
    assert!(
        matches!(err, IpcError::IncompatibleMessage { expected_type, .. } if expected_type == "lfd::ControlRequest@v4"),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("different message version or layout"),
        "{err}"
    );
}

#[test]
fn state_history_reaches_a_late_subscriber_and_latest_drains() {
    let n = names("hist");
    let node_a = create_node::<IpcService>("ipc_test_a").unwrap();
    let node_b = create_node::<IpcService>("ipc_test_b").unwrap();
    let publisher = open_publisher::<IpcService, PlantState>(&node_a, &n).unwrap();
    let state = |tick| PlantState {
        tick,
        ..Default::default()
    };
    publisher.publish(&state(1)).unwrap();
    publisher.publish(&state(2)).unwrap();
    // Connected after both were sent: iceoryx2 0.10 delivers the history (the newest, size 1)
    // when the publisher next updates its connections, i.e. with its next send.
    let subscriber = open_subscriber::<IpcService, PlantState>(&node_b, &n).unwrap();
    publisher.publish(&state(3)).unwrap();
    assert_eq!(subscriber.receive().unwrap().map(|s| s.tick), Some(2));
    assert_eq!(subscriber.receive().unwrap().map(|s| s.tick), Some(3));
    for tick in 4..=5 {
        publisher.publish(&state(tick)).unwrap();
    }
    assert!(subscriber.has_messages().unwrap());
    assert_eq!(
        subscriber.receive_latest().unwrap().map(|s| s.tick),
        Some(5)
    );
    assert_eq!(subscriber.receive_latest().unwrap(), None);
}

#[test]
fn a_wrong_version_field_is_dropped_on_receive() {
    let n = names("ver");
    let node = create_node::<IpcService>("ipc_test").unwrap();
    let subscriber = open_subscriber::<IpcService, TorqueCommand>(&node, &n).unwrap();
    let publisher = open_publisher::<IpcService, TorqueCommand>(&node, &n).unwrap();
    let bad = TorqueCommand {
        version: MESSAGE_VERSION + 1,
        ..Default::default()
    };
    publisher.publish(&bad).unwrap();
    let err = subscriber.receive().unwrap_err();
    assert!(
        matches!(err, IpcError::VersionMismatch { received, .. } if received == MESSAGE_VERSION + 1)
    );
    publisher.publish(&bad).unwrap();
    publisher
        .publish(&TorqueCommand {
            seq: 3,
            ..Default::default()
        })
        .unwrap();
    publisher.publish(&bad).unwrap();
    assert_eq!(subscriber.receive_latest().unwrap().map(|c| c.seq), Some(3));
}

/// What a `PlantState` of a future message version looks like to this build.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::PlantState@v4")]
struct PlantStateV2 {
    version: u32,
    flags: u32,
    tick: u64,
}

impl Message for PlantStateV2 {
    const TOPIC: Topic = Topic::State;
    const QOS: Qos = PlantState::QOS;
    fn version(&self) -> u32 {
        self.version
    }
}

/// Same type name and version, different layout (a field added without bumping the version).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::PlantState@v2")]
struct PlantStateSameNameOtherLayout {
    version: u32,
    flags: u32,
    tick: u64,
}

impl Message for PlantStateSameNameOtherLayout {
    const TOPIC: Topic = Topic::State;
    const QOS: Qos = PlantState::QOS;
    fn version(&self) -> u32 {
        self.version
    }
}

#[test]
fn a_peer_with_another_message_version_or_layout_is_refused() {
    let n = names("mismatch");
    let node_a = create_node::<IpcService>("ipc_test_plant").unwrap();
    let node_b = create_node::<IpcService>("ipc_test_daemon").unwrap();
    let _publisher = open_publisher::<IpcService, PlantState>(&node_a, &n).unwrap();

    let err = open_subscriber::<IpcService, PlantStateV2>(&node_b, &n).unwrap_err();
    assert!(
        matches!(err, IpcError::IncompatibleMessage { expected_type, .. } if expected_type == "lfd::PlantState@v4"),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains("different message version or layout"),
        "{text}"
    );
    assert!(text.contains(&n.name(Topic::State)), "{text}");

    let err =
        open_subscriber::<IpcService, PlantStateSameNameOtherLayout>(&node_b, &n).unwrap_err();
    assert!(
        matches!(err, IpcError::IncompatibleMessage { size: 16, .. }),
        "{err:?}"
    );

    // The other way round: the service created by the odd peer refuses this build too.
    let n2 = names("mismatch2");
    let _odd = open_publisher::<IpcService, PlantStateV2>(&node_a, &n2).unwrap();
    assert!(matches!(
        open_subscriber::<IpcService, PlantState>(&node_b, &n2),
        Err(IpcError::IncompatibleMessage { .. })
    ));
}

#[test]
fn a_second_command_publisher_is_refused() {
    let n = names("second");
    let node_a = create_node::<IpcService>("ipc_test_daemon1").unwrap();
    let node_b = create_node::<IpcService>("ipc_test_daemon2").unwrap();
    let first = open_publisher::<IpcService, TorqueCommand>(&node_a, &n).unwrap();
    let err = open_publisher::<IpcService, TorqueCommand>(&node_b, &n).unwrap_err();
    assert!(
        matches!(err, IpcError::PublisherLimit { max: 1, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("second instance"), "{err}");
    drop(first);
    // Released on drop: a successor can take over.
    open_publisher::<IpcService, TorqueCommand>(&node_b, &n).unwrap();
}

#[test]
fn events_wake_a_listener() {
    let n = names("event");
    let node = create_node::<IpcService>("ipc_test").unwrap();
    let listener = open_listener::<IpcService>(&node, &n, Topic::CommandEvent).unwrap();
    let notifier = open_notifier::<IpcService>(&node, &n, Topic::CommandEvent).unwrap();
    assert_eq!(listener.try_wait().unwrap(), 0);
    assert_eq!(notifier.notify().unwrap(), 1);
    assert!(listener.wait(Duration::from_millis(100)).unwrap() >= 1);
    assert_eq!(listener.wait(Duration::from_millis(1)).unwrap(), 0);
}

const CHILD_ENV: &str = "LFD_IPC_TEST_CHILD_PREFIX";

/// Runs only as the child of `a_killed_publisher_is_cleaned_up`: holds the command publisher
/// until it is killed.
#[test]
fn child_holding_command_publisher() {
    let Ok(prefix) = std::env::var(CHILD_ENV) else {
        return;
    };
    let n = ServiceNames::new(&prefix).unwrap();
    let node = create_node::<IpcService>("ipc_test_child").unwrap();
    let _publisher = open_publisher::<IpcService, TorqueCommand>(&node, &n).unwrap();
    println!("CHILD_READY");
    loop {
        std::thread::sleep(Duration::from_secs(1));
    }
}

#[test]
fn a_killed_publisher_is_cleaned_up() {
    let prefix = unique_prefix("killed");
    let n = ServiceNames::new(&prefix).unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_holding_command_publisher", "--nocapture"])
        .env(CHILD_ENV, &prefix)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let mut ready = false;
    for line in BufReader::new(stdout).lines() {
        if line.unwrap().contains("CHILD_READY") {
            ready = true;
            break;
        }
    }
    assert!(ready, "child did not start");

    let node = create_node::<IpcService>("ipc_test_successor").unwrap();
    assert!(matches!(
        open_publisher::<IpcService, TorqueCommand>(&node, &n),
        Err(IpcError::PublisherLimit { .. })
    ));

    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();

    // Another test's node creation may already have cleaned the dead child (iceoryx2 cleans
    // dead nodes on node creation), so the count is not asserted; the free slot is.
    let _report = cleanup_dead_nodes(&node);
    open_publisher::<IpcService, TorqueCommand>(&node, &n)
        .expect("the dead publisher's slot is free after cleanup");
}
