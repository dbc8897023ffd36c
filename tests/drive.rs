//! `spotdog drive` without a browser: the server streams frames, takes commands, answers
//! bad requests with an error status and ends on time (the page itself: tests/browser).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::Duration;

/// One HTTP/1.0 request (so the body comes whole, not chunked): the status and the body.
fn request(addr: &str, method: &str, path: &str, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(
        s,
        "{method} {path} HTTP/1.0\r\nHost: {addr}\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let status = text.split_whitespace().nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let body = text.split_once("\r\n\r\n").map(|(_, b)| b.to_string()).unwrap_or_default();
    (status, body)
}

#[test]
fn the_server_streams_takes_commands_and_refuses_bad_requests() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spotdog"))
        .args(["drive", "--port", "0", "--seconds", "6", "--slope", "5"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    out.read_line(&mut first).unwrap();
    let addr = first.split("http://").nth(1).and_then(|r| r.split('/').next()).expect(&first).to_string();
    std::thread::sleep(Duration::from_millis(1500));

    let (status, page) = request(&addr, "GET", "/", "");
    assert_eq!(status, 200);
    assert!(page.contains("spotdog drive") && page.contains("three.js r187"));
    let (status, body) = request(&addr, "GET", "/frames?after=10", "");
    assert_eq!(status, 200);
    let v: serde_json::Value = serde_json::from_str(&body).unwrap();
    let frames = v["frames"].as_array().unwrap();
    assert!(!frames.is_empty(), "{body}");
    assert_eq!(frames[0][0], 11, "the frames after number 10");
    assert_eq!(v["scene"]["slope_deg"].as_f64().map(f64::round), Some(5.0));
    let (status, body) = request(&addr, "GET", "/terrain?x=0&y=0", "");
    assert_eq!(status, 200);
    assert!(body.contains("\"kind\":\"plane\""));

    let (status, body) = request(&addr, "POST", "/command", r#"{"speed_mps": 0.1, "turn_deg_s": -20}"#);
    assert_eq!((status, body.contains("\"speed_mps\":0.1")), (200, true), "{body}");
    for (method, path, body, want, says) in [
        ("POST", "/command", r#"{"speed_mps": 5}"#, 400, "speed_mps = 5 is out of range"),
        ("POST", "/command", "{", 400, "bad command"),
        ("POST", "/command", r#"{"stride": 1}"#, 400, "unknown field `stride`"),
        ("POST", "/scene", r#"{"controller": "magic"}"#, 400, "bad scene"),
        ("POST", "/scene", r#"{"heading_deg": 1e9}"#, 400, "heading_deg"),
        ("GET", "/terrain?x=east", "", 400, "not a number"),
        ("GET", "/secret", "", 404, "no such page"),
        ("GET", "/quit", "", 405, "takes POST"),
    ] {
        let (status, text) = request(&addr, method, path, body);
        assert_eq!(status, want, "{method} {path} {body}: {text}");
        assert!(text.contains(says), "{method} {path} {body}: `{says}` not in {text}");
    }
    // Still serving after the bad requests.
    assert_eq!(request(&addr, "GET", "/frames", "").0, 200);

    let status = child.wait().unwrap();
    let mut rest = String::new();
    out.read_to_string(&mut rest).unwrap();
    assert!(status.success(), "{rest}");
    assert!(rest.contains("ended by the time was up") && rest.contains("real-time factor"), "{rest}");
}
