//! `bbm explore` as a server on the loopback address, driven by hostile clients: no token, a
//! wrong token, `../` paths and file-reading BSDF strings, oversized and malformed requests,
//! a burst of 10,000 requests; it must keep answering, and stop on SIGTERM.

#[path = "cli_support/mod.rs"]
mod support;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Stdio};
use std::time::Duration;

struct Server {
    child: Child,
    port: u16,
    token: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Start `bbm explore --no-browser` with `args`; its URL is the first line of stdout.
fn start(args: &[&str]) -> Server {
    let mut child = support::bbm()
        .args(["explore", "--no-browser", "-q"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let rest = line.trim().strip_prefix("http://127.0.0.1:").expect(&line);
    let (port, token) = rest.split_once("/?token=").unwrap();
    Server {
        child,
        port: port.parse().unwrap(),
        token: token.to_string(),
    }
}

/// Send raw bytes, return (status, body): the response read up to its Content-Length (the
/// connection may stay open), or to the end of the stream.
fn raw(port: u16, bytes: &[u8]) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let _ = s.write_all(bytes);
    let mut out = Vec::new();
    let mut buf = [0u8; 8192];
    let mut want: Option<usize> = None;
    loop {
        if let Some(n) = want {
            if out.len() >= n {
                break;
            }
        }
        match s.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => out.extend_from_slice(&buf[..n]),
        }
        if want.is_none() {
            if let Some(k) = out.windows(4).position(|w| w == b"\r\n\r\n") {
                let head = String::from_utf8_lossy(&out[..k]).to_ascii_lowercase();
                let len = head
                    .lines()
                    .find_map(|l| l.strip_prefix("content-length:"))
                    .and_then(|v| v.trim().parse::<usize>().ok());
                want = len.map(|n| k + 4 + n);
            }
        }
    }
    let text = String::from_utf8_lossy(&out);
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = match out.windows(4).position(|w| w == b"\r\n\r\n") {
        Some(k) => out[k + 4..].to_vec(),
        None => vec![],
    };
    (status, body)
}

fn get(srv: &Server, target: &str) -> (u16, Vec<u8>) {
    let req = format!(
        "GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n",
        srv.port
    );
    raw(srv.port, req.as_bytes())
}

fn with_token(srv: &Server, path: &str, query: &str) -> String {
    let sep = if query.is_empty() { "" } else { "&" };
    format!("{path}?token={}{sep}{query}", srv.token)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn the_token_is_needed_for_everything_and_the_page_comes_with_it() {
    let srv = start(&[]);
    for target in [
        "/",
        "/api/models",
        "/api/sphere?s=GGX()",
        "/?token=",
        "/?token=00",
    ] {
        assert_eq!(get(&srv, target).0, 403, "{target}");
    }
    let wrong = format!("/?token={}", "0".repeat(srv.token.len()));
    assert_eq!(get(&srv, &wrong).0, 403);
    let (status, page) = get(&srv, &with_token(&srv, "/", ""));
    assert_eq!(status, 200);
    assert!(text(&page).contains("bbm explore"));
    assert_eq!(srv.token.len(), 32);
    // another site's page reaching the port through DNS rebinding names another host
    let req = format!(
        "GET {} HTTP/1.1\r\nHost: evil.example:{}\r\n\r\n",
        with_token(&srv, "/", ""),
        srv.port
    );
    assert_eq!(raw(srv.port, req.as_bytes()).0, 403);
}

#[test]
fn no_request_reads_a_file_and_bad_ones_get_4xx_with_a_message() {
    let srv = start(&[]);
    let d = support::tempdir();
    let secret = d.path().join("secret.binary");
    std::fs::write(&secret, b"not yours").unwrap();
    let enc = |s: &str| s.replace(' ', "%20").replace('"', "%22");
    let s = secret.display().to_string();
    for bsdf in [
        format!("@{s}"),
        format!("Merl({s})"),
        format!("merl(\"{s}\")"),
        format!("{s}.fit:gold"),
        "@../../etc/passwd".to_string(),
    ] {
        let (status, body) = get(
            &srv,
            &with_token(&srv, "/api/sphere", &format!("s={}", enc(&bsdf))),
        );
        assert_eq!(status, 400, "{bsdf}");
        assert!(text(&body).contains("file"), "{bsdf}: {}", text(&body));
    }
    for (target, want) in [
        ("/../../etc/passwd", 404),
        ("/api/../../etc/passwd", 404),
        ("/api/sphere?s=GGX(roughness=", 400),
        ("/api/sphere?s=GGX()&size=100000", 400),
        ("/api/sphere?s=GGX()&lx=0&ly=0&lz=0", 400),
        ("/api/env?s=GGX()&map=99", 400),
        ("/api/env?s=GGX()&spp=1e9", 400),
        ("/api/polar?s=GGX()&n=1e12", 400),
        ("/api/sphere?s=%ZZ", 400),
        ("/api/sphere?s=a&s=b", 400),
        ("/api/sphere?s=GGX()&view=a", 400),
        ("/api/nothing", 404),
        ("/api/env", 400),
    ] {
        let (status, body) = get(
            &srv,
            &with_token(
                &srv,
                target.split('?').next().unwrap(),
                target.split_once('?').map_or("", |q| q.1),
            ),
        );
        assert_eq!(status, want, "{target}: {}", text(&body));
        assert!(text(&body).contains("\"error\""), "{target}");
    }
    // a bad string gets bbm's caret message
    let (_, body) = get(
        &srv,
        &with_token(&srv, "/api/bsdf", "s=GGX(roughnes%3D0.2)"),
    );
    assert!(
        text(&body).contains('^') && text(&body).contains("roughness"),
        "{}",
        text(&body)
    );
    // oversized target and body, a body that lies about its length, garbage
    let long = with_token(&srv, "/api/bsdf", &format!("s={}", "G".repeat(20_000)));
    assert_eq!(get(&srv, &long).0, 414);
    let big = format!(
        "POST {} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: 100000000\r\n\r\nxx",
        with_token(&srv, "/", ""),
        srv.port
    );
    assert_eq!(raw(srv.port, big.as_bytes()).0, 413);
    let (status, _) = raw(srv.port, b"\x00\x01garbage\r\n\r\n");
    assert!(status == 400 || status == 0, "{status}");
    let post = format!(
        "POST {} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: 2\r\nConnection: close\r\n\r\nxx",
        with_token(&srv, "/api/models", ""),
        srv.port
    );
    assert_eq!(raw(srv.port, post.as_bytes()).0, 405);
    // and it still answers
    assert_eq!(
        get(&srv, &with_token(&srv, "/api/sphere", "s=GGX()&size=16")).0,
        200
    );
}

/// 10,000 requests from 50 clients at once: every one is answered (200, 409 superseded or
/// 503 busy), memory stays bounded, and a request afterwards is served.
#[test]
fn a_burst_of_ten_thousand_requests_is_answered_and_the_server_lives_on() {
    let srv = start(&[]);
    let port = srv.port;
    let rss = |pid: u32| -> u64 {
        let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
        s.lines()
            .find(|l| l.starts_with("VmRSS:"))
            .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
            .unwrap_or(0)
    };
    let before = rss(srv.child.id());
    let counts = std::sync::Mutex::new(std::collections::BTreeMap::<u16, usize>::new());
    std::thread::scope(|scope| {
        for c in 0..50 {
            let (counts, token) = (&counts, &srv.token);
            scope.spawn(move || {
                for k in 0..200 {
                    let q = format!(
                        "/api/sphere?token={token}&s=GGX(roughness%3D0.{})&size=64&view=s{c}&seq={k}",
                        1 + k % 9
                    );
                    let req = format!("GET {q} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n");
                    let (status, _) = raw(port, req.as_bytes());
                    *counts.lock().unwrap().entry(status).or_default() += 1;
                }
            });
        }
    });
    let counts = counts.into_inner().unwrap();
    let total: usize = counts.values().sum();
    assert_eq!(total, 10_000);
    assert!(
        counts.keys().all(|s| [200, 409, 503].contains(s)),
        "{counts:?}"
    );
    assert!(counts.get(&200).is_some_and(|&n| n > 0), "{counts:?}");
    let after = rss(srv.child.id());
    assert!(
        after < before + 200_000,
        "resident memory grew from {before} kB to {after} kB"
    );
    assert_eq!(
        get(&srv, &with_token(&srv, "/api/sphere", "s=GGX()&size=16")).0,
        200
    );
}

#[test]
fn sigterm_stops_the_server() {
    let mut srv = start(&[]);
    assert_eq!(get(&srv, &with_token(&srv, "/api/models", "")).0, 200);
    let pid = srv.child.id().to_string();
    std::process::Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap();
    let status = srv.child.wait().unwrap();
    assert!(!status.success());
    assert!(TcpStream::connect(("127.0.0.1", srv.port)).is_err());
}

#[test]
fn command_line_bsdfs_and_maps_are_offered_and_bad_ones_stop_it_before_serving() {
    let d = support::tempdir();
    let map = d.path().join("m.hdr");
    std::fs::write(
        &map,
        bbm::envmap::hdr::encode(16, 8, &vec![bbm::Spectrum::ONE; 128]),
    )
    .unwrap();
    let srv = start(&[
        "--envmap",
        map.to_str().unwrap(),
        "GGX(roughness = 0.25)",
        "Lambertian()",
    ]);
    // HTTP/1.0: the answer is longer than tiny_http sends unchunked to an HTTP/1.1 client
    let req = format!(
        "GET {} HTTP/1.0\r\n\r\n",
        with_token(&srv, "/api/session", "")
    );
    let (status, body) = raw(srv.port, req.as_bytes());
    assert_eq!(status, 200);
    let j: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(j["bsdfs"].as_array().unwrap().len(), 2);
    assert!(j["maps"]
        .as_array()
        .unwrap()
        .iter()
        .any(|m| m.as_str().unwrap().ends_with("m.hdr")));
    assert!(j["fits"].as_array().unwrap().len() > 10);
    let (status, _) = get(
        &srv,
        &with_token(&srv, "/api/env", "s=Lambertian()&map=3&size=32"),
    );
    assert_eq!(status, 200);
    let o = support::run_with(
        {
            let mut c = support::bbm();
            c.args(["explore", "--no-browser", "GGX(roughnes=1)"]);
            c
        },
        "",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(support::stderr(&o).contains("roughness"));
}
