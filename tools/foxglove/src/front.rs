//! The address viewers connect to: a TCP front for the SDK's WebSocket server that also
//! admits clients speaking the protocol's older subprotocol name.
//!
//! The Foxglove SDK negotiates `foxglove.sdk.v1` and `foxglove.sdk.v1.1` only and answers a
//! client offering just `foxglove.websocket.v1` with HTTP 400. That is the same protocol under
//! its former name, and all that Foxglove Studio, older Lichtblick releases and clients built
//! on the ws-protocol libraries offer. The front reads each connection's HTTP upgrade request,
//! names the subprotocol as the SDK knows it where the client offered only the old name, and
//! puts the old name back into the SDK's answer; after the handshake it copies bytes both ways
//! untouched.
//! Clients offering an `sdk` name pass unchanged, so the SDK still picks between v1 and v1.1.

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// The subprotocol header, compared without regard to case as HTTP header names are.
const PROTOCOL_HEADER: &str = "sec-websocket-protocol";
/// The protocol's name before the Foxglove SDK renamed it.
const OLD_SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// The name the SDK gives the same protocol (channel advertisements with inline schemas).
const SDK_SUBPROTOCOL: &str = "foxglove.sdk.v1";
/// Both the SDK's names: a client offering either is the SDK's to negotiate.
const SDK_SUBPROTOCOLS: [&str; 2] = [SDK_SUBPROTOCOL, "foxglove.sdk.v1.1"];

/// An upgrade request or its answer larger than this is not a browser's or a viewer's.
const MAX_HEAD_BYTES: usize = 16 * 1024;
/// How long a connection may take to send its upgrade request: a client that opens a socket
/// and says nothing holds a thread no longer than this.
const HEAD_TIMEOUT: Duration = Duration::from_secs(10);
/// Connections served at once; more are closed at once (each holds two threads).
const MAX_CONNECTIONS: usize = 64;
/// The pause after a failed accept.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);

/// What the front did with a request's subprotocols.
#[derive(Debug, PartialEq, Eq)]
enum Offer {
    /// Forwarded as the client sent it: it offered one of the SDK's names, or no Foxglove
    /// name the front knows (the SDK then refuses it with its own answer).
    AsSent,
    /// The client offered only the old name; the request now offers the SDK's.
    Renamed,
}

/// The end of an HTTP head (request or status line and headers), if `buf` holds all of it.
fn head_end(buf: &[u8]) -> Option<usize> {
    buf.windows(4).position(|w| w == b"\r\n\r\n").map(|i| i + 4)
}

/// Splits a head into its first line and its header lines (without the closing blank line).
fn lines(head: &str) -> (&str, Vec<&str>) {
    let mut it = head.trim_end_matches("\r\n").split("\r\n");
    let first = it.next().unwrap_or_default();
    (first, it.collect())
}

/// The value of a header line named `name` (case-insensitive), if it is one.
fn header_value<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let (n, v) = line.split_once(':')?;
    n.trim().eq_ignore_ascii_case(name).then(|| v.trim())
}

/// Every subprotocol a head names, over all its protocol header lines.
fn protocols(head: &str) -> Vec<&str> {
    lines(head)
        .1
        .into_iter()
        .filter_map(|l| header_value(l, PROTOCOL_HEADER))
        .flat_map(|v| v.split(','))
        .map(str::trim)
        .collect()
}

/// `head` with its protocol header lines replaced by one naming `protocol`, where the first
/// of them stood; every other line kept as it was.
fn with_protocol(head: &str, protocol: &str) -> String {
    let (first, headers) = lines(head);
    let mut out = format!("{first}\r\n");
    let mut named = false;
    for line in headers {
        if header_value(line, PROTOCOL_HEADER).is_none() {
            out.push_str(line);
            out.push_str("\r\n");
        } else if !std::mem::replace(&mut named, true) {
            out.push_str(&format!("Sec-WebSocket-Protocol: {protocol}\r\n"));
        }
    }
    out.push_str("\r\n");
    out
}

/// The upgrade request as the SDK accepts it: where every subprotocol the client offered is
/// unknown to the SDK but the old name is among them, the offer becomes the SDK's name.
fn rewrite_request(head: &str) -> (String, Offer) {
    let offered = protocols(head);
    let sdk_known = offered.iter().any(|p| SDK_SUBPROTOCOLS.contains(p));
    if sdk_known || !offered.contains(&OLD_SUBPROTOCOL) {
        return (head.to_owned(), Offer::AsSent);
    }
    (with_protocol(head, SDK_SUBPROTOCOL), Offer::Renamed)
}

/// The SDK's answer as a client that offered only the old name expects it: the subprotocol
/// it accepted named as that client asked (a refusal names none and passes as it is).
fn rewrite_response(head: &str) -> String {
    if protocols(head) == [SDK_SUBPROTOCOL] {
        with_protocol(head, OLD_SUBPROTOCOL)
    } else {
        head.to_owned()
    }
}

/// Reads an HTTP head from `s`: the head as text and the bytes read past it (the first
/// WebSocket frames may arrive in the same segment as the SDK's answer).
fn read_head(s: &mut TcpStream) -> io::Result<(String, Vec<u8>)> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 2048];
    loop {
        if let Some(end) = head_end(&buf) {
            let rest = buf.split_off(end);
            let head = String::from_utf8(buf).map_err(|_| {
                io::Error::new(io::ErrorKind::InvalidData, "an HTTP head that is not UTF-8")
            })?;
            return Ok((head, rest));
        }
        if buf.len() > MAX_HEAD_BYTES {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!("an HTTP head longer than {MAX_HEAD_BYTES} bytes"),
            ));
        }
        match s.read(&mut chunk)? {
            0 => return Err(io::ErrorKind::UnexpectedEof.into()),
            n => buf.extend_from_slice(&chunk[..n]),
        }
    }
}

/// Copies `from` to `to` until either ends, then shuts both sockets so that the copy the
/// other way wakes up and ends too.
fn pump(mut from: TcpStream, mut to: TcpStream) {
    // Either end closing, or an error on either, ends the connection: nothing to report.
    let _ = io::copy(&mut from, &mut to);
    let _ = from.shutdown(Shutdown::Both);
    let _ = to.shutdown(Shutdown::Both);
}

/// One viewer's connection: the handshake through the rewrites, then both directions copied.
fn serve(mut client: TcpStream, sdk: SocketAddr) -> io::Result<()> {
    client.set_read_timeout(Some(HEAD_TIMEOUT))?;
    client.set_nodelay(true)?;
    let (request, early) = read_head(&mut client)?;
    let (request, offer) = rewrite_request(&request);
    let mut upstream = TcpStream::connect(sdk)?;
    upstream.set_read_timeout(Some(HEAD_TIMEOUT))?;
    upstream.set_nodelay(true)?;
    upstream.write_all(request.as_bytes())?;
    upstream.write_all(&early)?;
    let (response, rest) = read_head(&mut upstream)?;
    let response = match offer {
        Offer::Renamed => rewrite_response(&response),
        Offer::AsSent => response,
    };
    client.write_all(response.as_bytes())?;
    client.write_all(&rest)?;
    client.set_read_timeout(None)?;
    upstream.set_read_timeout(None)?;
    let (c, u) = (client.try_clone()?, upstream.try_clone()?);
    let inbound = std::thread::Builder::new()
        .name("view-front-in".into())
        .spawn(move || pump(c, u))?;
    pump(upstream, client);
    // The pump the other way ends once its sockets are shut; a panic there is a bug.
    inbound
        .join()
        .map_err(|_| io::Error::other("the inbound copy panicked"))
}

/// Accepts viewers on `listener` and serves each on its own thread against the SDK server at
/// `sdk`, for the life of the process.
pub fn spawn(listener: TcpListener, sdk: SocketAddr) -> io::Result<()> {
    std::thread::Builder::new()
        .name("view-front".into())
        .spawn(move || accept(&listener, sdk))?;
    Ok(())
}

fn accept(listener: &TcpListener, sdk: SocketAddr) {
    let open = Arc::new(AtomicUsize::new(0));
    for stream in listener.incoming() {
        let stream = match stream {
            Ok(s) => s,
            Err(e) => {
                // Out of descriptors repeats at once: back off rather than spin.
                eprintln!("lfd-foxglove: accepting a viewer: {e}");
                std::thread::sleep(ACCEPT_BACKOFF);
                continue;
            }
        };
        if open.fetch_add(1, Ordering::AcqRel) >= MAX_CONNECTIONS {
            open.fetch_sub(1, Ordering::AcqRel);
            eprintln!("lfd-foxglove: {MAX_CONNECTIONS} viewers connected: one more refused");
            continue;
        }
        let held = open.clone();
        let spawned = std::thread::Builder::new()
            .name("view-conn".into())
            .spawn(move || {
                serve_viewer(stream, sdk);
                held.fetch_sub(1, Ordering::AcqRel);
            });
        if let Err(e) = spawned {
            open.fetch_sub(1, Ordering::AcqRel);
            eprintln!("lfd-foxglove: no thread for a viewer: {e}");
        }
    }
}

/// Serves one viewer; a viewer that breaks its own connection ends only that connection.
fn serve_viewer(stream: TcpStream, sdk: SocketAddr) {
    let peer = stream
        .peer_addr()
        .map_or_else(|_| "a viewer".to_owned(), |p| format!("viewer {p}"));
    if let Err(e) = serve(stream, sdk) {
        eprintln!("lfd-foxglove: {peer}: {e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(protocol_lines: &[&str]) -> String {
        let mut r = String::from(
            "GET / HTTP/1.1\r\nHost: 127.0.0.1:8765\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n",
        );
        for l in protocol_lines {
            r.push_str(l);
            r.push_str("\r\n");
        }
        r.push_str(
            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n",
        );
        r
    }

    #[test]
    fn only_the_old_name_is_renamed_to_the_sdks() {
        let (r, offer) =
            rewrite_request(&request(&["Sec-WebSocket-Protocol: foxglove.websocket.v1"]));
        assert_eq!(offer, Offer::Renamed);
        assert_eq!(protocols(&r), [SDK_SUBPROTOCOL]);
        assert!(
            r.starts_with("GET / HTTP/1.1\r\n") && r.ends_with("\r\n\r\n"),
            "{r}"
        );
        assert!(
            r.contains("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"),
            "{r}"
        );
        assert_eq!(
            head_end(r.as_bytes()),
            Some(r.len()),
            "one blank line, at the end"
        );
    }

    #[test]
    fn header_names_are_matched_without_case_and_every_line_is_read() {
        let (r, offer) = rewrite_request(&request(&[
            "sec-websocket-protocol: x.other",
            "SEC-WEBSOCKET-PROTOCOL:foxglove.websocket.v1 , y.other",
        ]));
        assert_eq!(offer, Offer::Renamed);
        assert_eq!(protocols(&r), [SDK_SUBPROTOCOL]);
    }

    /// Each request goes to the SDK exactly as the client sent it.
    fn assert_forwarded_as_sent(offers: &[&[&str]]) {
        for lines in offers {
            let head = request(lines);
            assert_eq!(
                rewrite_request(&head),
                (head.clone(), Offer::AsSent),
                "{lines:?}"
            );
        }
    }

    #[test]
    fn an_offer_naming_the_sdk_is_left_for_the_sdk_to_choose() {
        assert_forwarded_as_sent(&[
            &["Sec-WebSocket-Protocol: foxglove.websocket.v1, foxglove.sdk.v1"],
            &["Sec-WebSocket-Protocol: foxglove.sdk.v1.1"],
            &[
                "Sec-WebSocket-Protocol: foxglove.websocket.v1",
                "Sec-WebSocket-Protocol: foxglove.sdk.v1",
            ],
        ]);
    }

    #[test]
    fn an_offer_without_a_foxglove_name_reaches_the_sdk_unchanged() {
        assert_forwarded_as_sent(&[&[], &["Sec-WebSocket-Protocol: foxglove.websocket.v10"]]);
    }

    #[test]
    fn the_answer_names_the_old_protocol_and_keeps_the_rest() {
        let sdk = "HTTP/1.1 101 Switching Protocols\r\nconnection: Upgrade\r\nupgrade: websocket\r\n\
                   sec-websocket-accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo=\r\n\
                   sec-websocket-protocol: foxglove.sdk.v1\r\n\r\n";
        let r = rewrite_response(sdk);
        assert_eq!(
            r,
            "HTTP/1.1 101 Switching Protocols\r\nconnection: Upgrade\r\nupgrade: websocket\r\n\
             sec-websocket-accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo=\r\n\
             Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n"
        );
    }

    /// Through the front to the real SDK server: an old client is upgraded under the name it
    /// asked for and receives the SDK's serverInfo; a client offering nothing known gets the
    /// SDK's own refusal.
    #[test]
    fn the_sdk_server_behind_the_front_admits_an_old_client() {
        let ctx = foxglove::Context::new();
        let server = foxglove::WebSocketServer::new()
            .name("front test")
            .bind("127.0.0.1", 0)
            .context(&ctx)
            .start_blocking()
            .expect("the SDK's server on loopback");
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let front = listener.local_addr().unwrap();
        spawn(listener, SocketAddr::from(([127, 0, 0, 1], server.port()))).unwrap();

        let handshake = |protocol: &str| {
            let mut s = TcpStream::connect(front).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
            let line = format!("Sec-WebSocket-Protocol: {protocol}");
            s.write_all(request(&[&line]).as_bytes()).unwrap();
            let (head, rest) = read_head(&mut s).expect("an answer");
            (s, head, rest)
        };

        let (mut s, head, mut rest) = handshake(OLD_SUBPROTOCOL);
        assert!(head.starts_with("HTTP/1.1 101"), "{head}");
        assert_eq!(protocols(&head), [OLD_SUBPROTOCOL], "{head}");
        // The server's first frame is serverInfo, a text frame, unmasked from a server.
        let mut chunk = [0u8; 4096];
        while !String::from_utf8_lossy(&rest).contains("\"serverInfo\"") {
            let n = s.read(&mut chunk).expect("the first frame");
            assert!(n > 0, "closed before serverInfo");
            rest.extend_from_slice(&chunk[..n]);
        }
        assert_eq!(rest[0] & 0x0f, 0x1, "a text frame first");

        let (_, head, _) = handshake("x.unknown.v1");
        assert!(head.starts_with("HTTP/1.1 400"), "{head}");
        server.stop().wait_blocking();
    }

    /// Connections past the limit are closed at once, not queued behind silent ones.
    #[test]
    fn a_connection_past_the_limit_is_closed() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let front = listener.local_addr().unwrap();
        // Nothing listens upstream: no connection here gets past its handshake anyway.
        spawn(listener, SocketAddr::from(([127, 0, 0, 1], 9))).unwrap();
        let silent: Vec<TcpStream> = (0..MAX_CONNECTIONS)
            .map(|_| TcpStream::connect(front).unwrap())
            .collect();
        let mut extra = TcpStream::connect(front).unwrap();
        extra.set_read_timeout(Some(HEAD_TIMEOUT / 2)).unwrap();
        let mut byte = [0u8; 1];
        assert_eq!(extra.read(&mut byte).expect("closed, not timed out"), 0);
        drop(silent);
    }

    #[test]
    fn a_head_is_found_only_when_complete() {
        assert_eq!(head_end(b"GET / HTTP/1.1\r\nHost: a\r\n"), None);
        assert_eq!(head_end(b"GET / HTTP/1.1\r\n\r\nxy"), Some(18));
    }
}
