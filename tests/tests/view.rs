//! `lfdctl view` against a running stack, through a real WebSocket client that is neither
//! lfd's nor Foxglove's code (tungstenite): the Foxglove WebSocket protocol's server info and
//! channel advertisements, joint states streamed while the stack runs (binary `messageData`
//! frames whose protobuf payload decodes), the URDF sent to a subscriber that came late, a
//! close at SIGTERM, a client offering only the protocol's older subprotocol name admitted; and
//! clear errors for an address the server cannot use.

use std::collections::{BTreeMap, BTreeSet};
use std::net::TcpStream;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use foxglove::messages::JointStates;
use lfd_e2e::{Stack, wait_for};
use prost::Message as _;
use serde_json::{Value, json};
use tungstenite::client::IntoClientRequest as _;
use tungstenite::handshake::HandshakeError;
use tungstenite::handshake::client::Response;
use tungstenite::{Message, WebSocket};

/// The subprotocol the Foxglove SDK 0.30 server speaks with inline schemas, and the same
/// protocol's older name, which only lfd's front in lfd-foxglove admits.
const SUBPROTOCOL: &str = "foxglove.sdk.v1";
const OLD_SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// Every topic a recording holds, which the live view advertises too.
const TOPICS: [&str; 11] = [
    "/joint_states",
    "/joint_states/reference",
    "/joint_states/setpoint",
    "/tf",
    "/arm/skeleton",
    "/end_frame/path",
    "/scene",
    "/lfd/loop",
    "/lfd/status",
    "/lfd/log",
    "/robot_description",
];

/// Our subscription ids (the client picks them).
const JOINT_STATES_SUB: u32 = 7;
const URDF_SUB: u32 = 8;

/// Binary server opcode of `messageData`.
const MESSAGE_DATA: u8 = 0x01;

/// The port the server announced in lfdctl's log (lfdctl runs lfd-foxglove in its place).
fn announced_port(stack: &Stack) -> Option<u16> {
    let log = stack.log("lfdctl");
    let marker = "live at ws://127.0.0.1:";
    let rest = &log[log.find(marker)? + marker.len()..];
    rest[..rest.find(|c: char| !c.is_ascii_digit())?]
        .parse()
        .ok()
}

/// A WebSocket connection to `port` offering `protocols`; reads on it give up after 100 ms
/// so that every wait below has a deadline.
fn connect(
    port: u16,
    protocols: &str,
) -> Result<(WebSocket<TcpStream>, Response), tungstenite::Error> {
    let mut request = format!("ws://127.0.0.1:{port}/")
        .into_client_request()
        .unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", protocols.parse().unwrap());
    let stream = TcpStream::connect(("127.0.0.1", port)).expect("connecting to lfdctl view");
    stream
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut attempt = tungstenite::client::client(request, stream);
    loop {
        match attempt {
            Ok(done) => return Ok(done),
            Err(HandshakeError::Failure(e)) => return Err(e),
            Err(HandshakeError::Interrupted(mid)) => {
                assert!(Instant::now() < deadline, "no handshake answer in 10 s");
                attempt = mid.handshake();
            }
        }
    }
}

/// The next message before `deadline`, or `None`.
fn next(ws: &mut WebSocket<TcpStream>, deadline: Instant) -> Option<Message> {
    while Instant::now() < deadline {
        match ws.read() {
            Ok(m) => return Some(m),
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => panic!("reading from lfdctl view: {e}"),
        }
    }
    None
}

/// A text message as JSON.
fn json_of(m: &Message) -> Option<Value> {
    match m {
        Message::Text(t) => Some(serde_json::from_str(t).expect("a JSON text message")),
        _ => None,
    }
}

/// Whether the server closes the connection before `deadline`.
fn closed_by(ws: &mut WebSocket<TcpStream>, deadline: Instant) -> bool {
    while Instant::now() < deadline {
        match ws.read() {
            Ok(Message::Close(_)) => return true,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(
                tungstenite::Error::ConnectionClosed
                | tungstenite::Error::AlreadyClosed
                | tungstenite::Error::Protocol(_),
            ) => return true,
            Err(tungstenite::Error::Io(e)) => {
                eprintln!("connection ended: {e}");
                return true;
            }
            Err(e) => panic!("reading from lfdctl view: {e}"),
        }
    }
    false
}

/// A viewer on Foxglove's own ws-protocol client library, which offers only the protocol's
/// old subprotocol name: it is answered under that name, gets the server's name and every
/// channel, and receives joint states (payloads of at least a position per joint) with
/// increasing log times.
fn old_protocol_client_library(stack: &Stack, port: u16, joints: usize) {
    lfd_e2e::NODE_WS_PROTOCOL.require();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("node");
    let out = Command::new("node")
        .arg(dir.join("old_client.js"))
        .arg(format!("ws://127.0.0.1:{port}"))
        .arg("100")
        .output()
        .expect("running node");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the ws-protocol client: {}\n{stderr}\n{}",
        out.status,
        stack.log("lfdctl")
    );
    let seen: Value = serde_json::from_slice(&out.stdout).expect("the client's JSON line");
    eprintln!("ws-protocol client: {seen}");
    assert_eq!(seen["subprotocol"], OLD_SUBPROTOCOL, "{seen}");
    assert_eq!(
        seen["serverName"],
        format!("lfd {}", stack.prefix()),
        "{seen}"
    );
    let topics: BTreeSet<&str> = seen["topics"]
        .as_array()
        .expect("topics")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(TOPICS.iter().all(|t| topics.contains(t)), "{seen}");
    assert_eq!(seen["messages"], 100, "{seen}");
    assert_eq!(seen["increasing"], true, "{seen}");
    // A joint's position alone is a tagged double, 9 bytes.
    let bytes = seen["bytes"].as_u64().unwrap_or(0) as usize;
    assert!(bytes >= 100 * joints * 9, "{seen}");
}

#[test]
fn lfdctl_view_advertises_the_channels_and_streams_joint_states() {
    let mut stack = Stack::holding("view");
    let joints = stack.status().expect("status")["joint_count"]
        .as_u64()
        .expect("joint_count") as usize;
    stack.spawn("lfdctl", &["view", "--port", "0"]);
    let port = wait_for(Duration::from_secs(20), || announced_port(&stack))
        .unwrap_or_else(|| panic!("lfdctl view announced no port:\n{}", stack.log("lfdctl")));

    // A client offering only the protocol's older name (Foxglove Studio, older Lichtblick)
    // is admitted by lfd's front and told the name it asked for; one offering no Foxglove
    // name is refused by the SDK.
    let (mut old, response) = connect(port, OLD_SUBPROTOCOL).unwrap_or_else(|e| {
        panic!(
            "offering only {OLD_SUBPROTOCOL}: {e}\n{}",
            stack.log("lfdctl")
        )
    });
    assert_eq!(
        response.headers()["sec-websocket-protocol"],
        OLD_SUBPROTOCOL,
        "subprotocol answered to an old client"
    );
    let info = next(&mut old, Instant::now() + Duration::from_secs(10))
        .as_ref()
        .and_then(json_of)
        .expect("a first text message on the old subprotocol");
    assert_eq!(info["op"], "serverInfo", "{info}");
    drop(old);
    match connect(port, "x.unknown.v1") {
        Err(tungstenite::Error::Http(r)) => assert_eq!(r.status(), 400),
        Err(e) => panic!("offering no Foxglove subprotocol: {e}"),
        Ok(_) => panic!("a client offering no Foxglove subprotocol was accepted"),
    }

    let (mut ws, response) = connect(port, &format!("{OLD_SUBPROTOCOL}, {SUBPROTOCOL}"))
        .unwrap_or_else(|e| panic!("handshake: {e}\n{}", stack.log("lfdctl")));
    assert_eq!(
        response.headers()["sec-websocket-protocol"],
        SUBPROTOCOL,
        "negotiated subprotocol"
    );

    let deadline = Instant::now() + Duration::from_secs(10);
    let info = next(&mut ws, deadline)
        .as_ref()
        .and_then(json_of)
        .expect("a first text message");
    assert_eq!(info["op"], "serverInfo", "{info}");
    assert_eq!(info["name"], format!("lfd {}", stack.prefix()), "{info}");
    assert!(info["capabilities"].is_array(), "{info}");

    let mut channels: BTreeMap<String, Value> = BTreeMap::new();
    while !TOPICS.iter().all(|t| channels.contains_key(*t)) {
        let m = next(&mut ws, deadline).unwrap_or_else(|| {
            panic!(
                "only {:?} advertised in 10 s",
                channels.keys().collect::<Vec<_>>()
            )
        });
        if let Some(v) = json_of(&m)
            && v["op"] == "advertise"
        {
            for c in v["channels"].as_array().expect("advertise.channels") {
                channels.insert(c["topic"].as_str().expect("topic").to_owned(), c.clone());
            }
        }
    }
    let js = &channels["/joint_states"];
    assert_eq!(js["encoding"], "protobuf", "{js}");
    assert_eq!(js["schemaName"], "foxglove.JointStates", "{js}");
    assert_eq!(js["schemaEncoding"], "protobuf", "{js}");
    assert!(
        !js["schema"].as_str().unwrap_or_default().is_empty(),
        "{js}"
    );
    assert_eq!(
        channels["/tf"]["schemaName"], "foxglove.FrameTransforms",
        "{}",
        channels["/tf"]
    );
    let urdf_channel = &channels["/robot_description"];
    assert_eq!(urdf_channel["encoding"], "json", "{urdf_channel}");

    // The URDF was logged before this client came: it must be sent again on subscribing.
    let subscribe = json!({
        "op": "subscribe",
        "subscriptions": [
            {"id": JOINT_STATES_SUB, "channelId": js["id"]},
            {"id": URDF_SUB, "channelId": urdf_channel["id"]},
        ],
    });
    ws.send(Message::text(subscribe.to_string()))
        .expect("sending subscribe");

    let mut stamps_ns: Vec<u64> = Vec::new();
    let mut urdf: Option<String> = None;
    let mut first_arrival: Option<Instant> = None;
    let deadline = Instant::now() + Duration::from_secs(20);
    while stamps_ns.len() < 200 || urdf.is_none() {
        let m = next(&mut ws, deadline).unwrap_or_else(|| {
            panic!(
                "by the deadline: {} joint states, URDF {}:\n{}",
                stamps_ns.len(),
                urdf.is_some(),
                stack.log("lfdctl")
            )
        });
        let Message::Binary(frame) = m else { continue };
        assert!(frame.len() >= 13, "a {}-byte binary frame", frame.len());
        assert_eq!(frame[0], MESSAGE_DATA, "opcode");
        let sub = u32::from_le_bytes(frame[1..5].try_into().unwrap());
        let stamp_ns = u64::from_le_bytes(frame[5..13].try_into().unwrap());
        let payload = &frame[13..];
        match sub {
            JOINT_STATES_SUB => {
                let states = JointStates::decode(payload).expect("a foxglove.JointStates");
                assert_eq!(states.joints.len(), joints, "joints in {states:?}");
                let names: BTreeSet<&str> = states.joints.iter().map(|j| j.name.as_str()).collect();
                assert_eq!(names.len(), joints, "distinct joint names: {names:?}");
                for j in &states.joints {
                    let q = j.position.expect("a position");
                    assert!(q.is_finite(), "{}: position {q}", j.name);
                }
                first_arrival.get_or_insert_with(Instant::now);
                stamps_ns.push(stamp_ns);
            }
            URDF_SUB => {
                let v: Value = serde_json::from_slice(payload).expect("JSON /robot_description");
                let text = v["data"].as_str().expect("data").to_owned();
                assert!(text.contains("<robot"), "not a URDF: {text:.200}");
                urdf = Some(text);
            }
            other => panic!("a frame for subscription {other}, which this client never made"),
        }
    }
    let arrival_s = first_arrival.unwrap().elapsed().as_secs_f64();
    let arrival_hz = (stamps_ns.len() - 1) as f64 / arrival_s;
    assert!(
        stamps_ns.windows(2).all(|w| w[1] > w[0]),
        "log times increase"
    );
    let span_s = (stamps_ns[stamps_ns.len() - 1] - stamps_ns[0]) as f64 * 1e-9;
    let stamped_hz = (stamps_ns.len() - 1) as f64 / span_s;
    eprintln!(
        "view: {} joint states of {joints} joints, {stamped_hz:.1} Hz by their log times, \
         {arrival_hz:.1} Hz by arrival",
        stamps_ns.len()
    );
    // --every-ticks 10 at 1 kHz is 100 Hz; half of it still shows the arm moving.
    assert!(stamped_hz >= 50.0, "joint states at {stamped_hz:.1} Hz");
    assert!(
        arrival_hz >= 50.0,
        "joint states arrived at {arrival_hz:.1} Hz"
    );

    old_protocol_client_library(&stack, port, joints);

    stack.signal("lfdctl", libc::SIGTERM);
    assert!(
        closed_by(&mut ws, Instant::now() + Duration::from_secs(10)),
        "the connection stayed open after SIGTERM"
    );
    let status = stack
        .wait_exit("lfdctl", Duration::from_secs(10))
        .expect("lfdctl view exits at SIGTERM");
    let log = stack.log("lfdctl");
    assert!(status.success(), "{status}:\n{log}");
    assert!(log.contains("stopped"), "{log}");
    stack.assert_still_holding();
}

#[test]
fn lfdctl_view_names_the_flag_and_value_of_an_address_it_cannot_use() {
    let stack = Stack::new("view_err", "");
    let stderr = |args: &[&str]| {
        let out = stack.lfdctl(args);
        let text = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!out.status.success(), "{args:?} succeeded:\n{text}");
        text
    };

    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let err = stderr(&["view", "--port", &port]);
    assert!(
        err.contains(&format!("--bind 127.0.0.1 --port {port}")) && err.contains("another --port"),
        "a port in use:\n{err}"
    );

    let err = stderr(&["view", "--bind", "300.1.2.3"]);
    assert!(
        err.contains("--bind") && err.contains("300.1.2.3"),
        "not an IP address:\n{err}"
    );

    // 192.0.2.1 is TEST-NET-1 (RFC 5737): no interface of a test host has it.
    let err = stderr(&["view", "--bind", "192.0.2.1", "--port", "0"]);
    assert!(
        err.contains("--bind 192.0.2.1 --port 0") && err.contains("another --bind"),
        "an address of no interface:\n{err}"
    );
}
