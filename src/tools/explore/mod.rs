//! `bbm explore`: an interactive BSDF explorer in the browser. A small HTTP server on
//! 127.0.0.1 (tiny_http) answers the page's requests ([`api`]) with renders and plots made
//! by the same code as the command-line tools.
//!
//! Bounded work: one thread takes the connections and checks each request (token, size,
//! target) at once; accepted requests go into a queue of [`QUEUE`] slots served by a few
//! workers, and a request that finds the queue full gets 503 at once. Each view's requests
//! carry a sequence number (`view=`, `seq=`): a queued request older than the newest of its
//! view is answered 409 without being computed (a slider dragged fast costs one render, not
//! one per position). Ctrl-C or SIGTERM ends the process through bbm's signal handler (which
//! also removes a fit file being written).

pub mod api;
pub mod page;

use crate::bsdf::Bsdf;
use crate::envmap::EnvMap;
use crate::error::{Error, Result};
use crate::image::Image;
use std::collections::HashMap;
use std::io::Read;
use std::sync::{Arc, Mutex};

/// Requests waiting for a worker at most; more get 503.
pub const QUEUE: usize = 64;
/// BSDFs kept imported (by their string), images kept for progressive refinement.
const CACHED_BSDFS: usize = 64;
const CACHED_IMAGES: usize = 4;
/// Views whose newest sequence number is remembered (oldest forgotten first).
const VIEWS: usize = 1024;

/// A validated `bbm explore` run.
#[derive(Clone, Debug)]
pub struct ExploreConfig {
    /// BSDF arguments of the command line (strings, @FILE, FILE.fit:MATERIAL): trusted.
    pub bsdfs: Vec<String>,
    /// Environment maps besides the built-in ones.
    pub envmaps: Vec<crate::envmap::load::EnvSource>,
    /// 0: a free port.
    pub port: u16,
    pub open_browser: bool,
}

/// What the handlers share.
pub struct State {
    pub token: String,
    /// The command line's BSDFs, as their canonical strings.
    pub bsdfs: Vec<String>,
    pub maps: Vec<EnvMap>,
    imported: Mutex<Vec<(String, Arc<dyn Bsdf>)>>,
    images: Mutex<Vec<(String, u64, Image)>>,
    newest: Mutex<(HashMap<String, u64>, std::collections::VecDeque<String>)>,
}

impl State {
    /// A state with the given BSDFs (already trusted strings) and maps.
    pub fn new(token: String, bsdfs: Vec<(String, Arc<dyn Bsdf>)>, maps: Vec<EnvMap>) -> State {
        State {
            token,
            bsdfs: bsdfs.iter().map(|b| b.0.clone()).collect(),
            maps,
            imported: Mutex::new(bsdfs),
            images: Mutex::new(Vec::new()),
            newest: Mutex::new(Default::default()),
        }
    }

    /// Import a BSDF string (cached; the caller has checked that it names no file).
    pub fn bsdf(&self, s: &str) -> std::result::Result<Arc<dyn Bsdf>, String> {
        let mut cache = self.imported.lock().map_err(|_| "internal error")?;
        if let Some(k) = cache.iter().position(|(k, _)| k == s) {
            let hit = cache.remove(k);
            let b = hit.1.clone();
            cache.push(hit);
            return Ok(b);
        }
        drop(cache);
        let imported = crate::bsdf_arg::load_bsdf(s, &crate::importer::StringImporter)
            .map_err(|e| e.to_string())?;
        let b: Arc<dyn Bsdf> = Arc::from(imported.bsdf);
        let mut cache = self.imported.lock().map_err(|_| "internal error")?;
        // The command line's BSDFs stay; the oldest of the others goes.
        if cache.len() >= CACHED_BSDFS + self.bsdfs.len() {
            cache.remove(self.bsdfs.len());
        }
        cache.push((s.to_string(), b.clone()));
        Ok(b)
    }

    /// The shipped fitted materials, as `file:material`.
    pub fn fit_materials(&self) -> Vec<String> {
        crate::fits::shipped_names()
            .filter_map(crate::fits::shipped)
            .flat_map(|f| {
                let file = f.name.clone();
                f.entries()
                    .iter()
                    .map(move |e| format!("{file}:{}", e.material))
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// A shipped fitted material `file:material` (never a file on disk).
    pub fn fit_bsdf(&self, r: &str) -> std::result::Result<Arc<dyn Bsdf>, String> {
        let (file, material) = r
            .split_once(':')
            .ok_or("a fitted material is `file:material`")?;
        let fit =
            crate::fits::shipped(file).ok_or_else(|| format!("no shipped fit file `{file}`"))?;
        let entry = fit
            .get(material)
            .ok_or_else(|| format!("`{file}` has no material `{material}`"))?;
        let s = fit.bsdf_string(entry).to_string();
        self.bsdf(&s)
    }

    /// The mean of passes 0..=`pass` of the image `key`, rendering what the cache lacks
    /// (a request for pass k after passes 0..k-1 renders one pass).
    pub fn accumulate(&self, key: &str, pass: u64, render: impl Fn(u64) -> Image) -> Image {
        let cached = self.images.lock().ok().and_then(|mut c| {
            let k = c.iter().position(|e| e.0 == key && e.1 <= pass)?;
            Some(c.remove(k))
        });
        let (mut done, mut sum) = match cached {
            Some((_, n, img)) => (n, img),
            None => (0, Image::new(0, 0)),
        };
        while done <= pass {
            let img = render(done);
            if sum.width() == 0 {
                sum = img;
            } else {
                for (s, v) in sum.pixels_mut().iter_mut().zip(img.pixels()) {
                    for c in 0..3 {
                        s[c] += v[c];
                    }
                }
            }
            done += 1;
        }
        let mut mean = sum.clone();
        mean.scale(1.0 / done as f64);
        if let Ok(mut c) = self.images.lock() {
            if c.len() >= CACHED_IMAGES {
                c.remove(0);
            }
            c.push((key.to_string(), done, sum));
        }
        mean
    }

    /// Note that `seq` was sent for `view`; whether it is the newest so far.
    pub fn note_seq(&self, view: &str, seq: u64) {
        if let Ok(mut g) = self.newest.lock() {
            let (map, order) = &mut *g;
            let e = map.entry(view.to_string()).or_insert_with(|| {
                order.push_back(view.to_string());
                0
            });
            *e = (*e).max(seq);
            while order.len() > VIEWS {
                if let Some(old) = order.pop_front() {
                    map.remove(&old);
                }
            }
        }
    }

    /// Whether a newer request of `view` than `seq` has arrived.
    pub fn is_stale(&self, view: &str, seq: u64) -> bool {
        self.newest
            .lock()
            .ok()
            .and_then(|g| g.0.get(view).copied())
            .is_some_and(|newest| newest > seq)
    }
}

/// A random token of 128 bits from the operating system, in hex.
pub fn new_token() -> String {
    use rand::RngCore;
    let mut b = [0u8; 16];
    rand::rngs::OsRng.fill_bytes(&mut b);
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Start the explorer's state from a configuration: the command line's BSDFs imported (an
/// error before the server starts), the built-in maps and the named ones loaded.
pub fn prepare(cfg: &ExploreConfig, ctx: &super::Context) -> Result<State> {
    let mut bsdfs = Vec::new();
    for arg in &cfg.bsdfs {
        let imported = ctx.load_bsdf(arg)?;
        let s = crate::bsdf::to_bsdf_string(imported.bsdf.as_ref());
        bsdfs.push((s, Arc::from(imported.bsdf)));
    }
    let mut maps = Vec::new();
    for n in crate::envmap::builtin::NAMES {
        maps.push(crate::envmap::builtin::make(n)?);
    }
    for src in &cfg.envmaps {
        maps.push(src.load()?);
    }
    Ok(State::new(new_token(), bsdfs, maps))
}

/// Run `bbm explore`: serve until the process is stopped.
pub fn run(cfg: &ExploreConfig, ctx: &super::Context) -> Result<()> {
    let state = Arc::new(prepare(cfg, ctx)?);
    let server = tiny_http::Server::http(("127.0.0.1", cfg.port))
        .map_err(|e| Error::Usage(format!("cannot listen on 127.0.0.1:{}: {e}", cfg.port)))?;
    let port = server.server_addr().to_ip().map_or(cfg.port, |a| a.port());
    let url = format!("http://127.0.0.1:{port}/?token={}", state.token);
    if !ctx.quiet {
        crate::console::note(format_args!(
            "bbm explore: serving {} BSDF(s) and {} environment maps at {url} (Ctrl-C stops it)",
            state.bsdfs.len(),
            state.maps.len()
        ));
    }
    let mut out = crate::console::Stdout::new();
    out.line(format_args!("{url}"))?;
    out.finish()?;
    if cfg.open_browser {
        open_browser(&url);
    }
    serve(&server, state, port);
    Ok(())
}

/// Ask the desktop to open `url` (quietly nothing where there is none).
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    let _ = std::process::Command::new(opener)
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
}

/// A request checked and waiting for a worker.
struct Job {
    request: tiny_http::Request,
    path: String,
    query: HashMap<String, String>,
    view: Option<(String, u64)>,
}

/// Take connections, refuse bad requests at once, queue the others for the workers.
pub fn serve(server: &tiny_http::Server, state: Arc<State>, port: u16) {
    let (tx, rx) = std::sync::mpsc::sync_channel::<Job>(QUEUE);
    let rx = Arc::new(Mutex::new(rx));
    let workers = crate::limits::resolved_threads(0).clamp(2, 8);
    for k in 0..workers {
        let (rx, state) = (rx.clone(), state.clone());
        let _ = std::thread::Builder::new()
            .name(format!("bbm-explore-{k}"))
            .spawn(move || work(&rx, &state));
    }
    for mut request in server.incoming_requests() {
        let job = match admit(&mut request, &state, port) {
            Ok((path, query, view)) => Job {
                request,
                path,
                query,
                view,
            },
            Err(reply) => {
                respond(request, reply);
                continue;
            }
        };
        if let Err(std::sync::mpsc::TrySendError::Full(job)) = tx.try_send(job) {
            respond(job.request, api::Reply::error(503, "busy: try again"));
        }
    }
}

/// What a checked request asks for: its path, query and (view, seq).
type Admitted = (String, HashMap<String, String>, Option<(String, u64)>);

/// Check a request before it is queued: its size, host, target and token.
fn admit(
    request: &mut tiny_http::Request,
    state: &State,
    port: u16,
) -> std::result::Result<Admitted, api::Reply> {
    let refuse = |s: u16, m: &str| Err(api::Reply::error(s, m));
    if request.url().len() > api::MAX_URL {
        return refuse(414, "the request target is too long");
    }
    if request.body_length().is_some_and(|n| n > api::MAX_BODY) {
        return refuse(413, "the request body is too large");
    }
    let mut body = Vec::new();
    let read = request
        .as_reader()
        .take(api::MAX_BODY as u64 + 1)
        .read_to_end(&mut body);
    if read.is_err() || body.len() > api::MAX_BODY {
        return refuse(413, "the request body is too large");
    }
    if !host_is_local(request, port) {
        return refuse(403, "requests must be addressed to 127.0.0.1 or localhost");
    }
    let Some((path, query)) = api::parse_target(request.url()) else {
        return refuse(400, "a malformed request target");
    };
    if !api::token_matches(query.get("token"), &state.token) {
        return refuse(
            403,
            "a missing or wrong token: open the URL bbm explore printed",
        );
    }
    let view = match (
        query.get("view"),
        query.get("seq").map(|s| s.parse::<u64>()),
    ) {
        (Some(v), Some(Ok(seq))) => Some((v.clone(), seq)),
        (None, None) => None,
        _ => return refuse(400, "`view` and `seq` (a number) go together"),
    };
    if let Some((v, seq)) = &view {
        state.note_seq(v, *seq);
    }
    Ok((path.to_string(), query, view))
}

/// The Host header names this server (a page of another site cannot reach it through DNS
/// rebinding); a request without one (HTTP/1.0) passes.
fn host_is_local(request: &tiny_http::Request, port: u16) -> bool {
    let host = request
        .headers()
        .iter()
        .find(|h| h.field.equiv("Host"))
        .map(|h| h.value.as_str().to_string());
    match host {
        None => true,
        Some(h) => [format!("127.0.0.1:{port}"), format!("localhost:{port}")].contains(&h),
    }
}

/// A worker: take queued jobs; skip stale ones; answer the others.
fn work(rx: &Mutex<std::sync::mpsc::Receiver<Job>>, state: &State) {
    loop {
        let job = match rx.lock() {
            Ok(r) => match r.recv() {
                Ok(j) => j,
                Err(_) => return,
            },
            Err(_) => return,
        };
        if let Some((v, seq)) = &job.view {
            if state.is_stale(v, *seq) {
                respond(
                    job.request,
                    api::Reply::error(409, "superseded by a newer request"),
                );
                continue;
            }
        }
        let method = job.request.method().as_str().to_string();
        let req = api::Request {
            method: &method,
            path: &job.path,
            query: job.query,
        };
        let reply =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| api::handle(state, &req)))
                .unwrap_or_else(|_| api::Reply::error(500, "internal error"));
        respond(job.request, reply);
    }
}

fn respond(request: tiny_http::Request, reply: api::Reply) {
    let ct = tiny_http::Header::from_bytes("Content-Type", reply.content_type).ok();
    let nosniff = tiny_http::Header::from_bytes("X-Content-Type-Options", "nosniff").ok();
    let mut r = tiny_http::Response::from_data(reply.body).with_status_code(reply.status);
    for h in [ct, nosniff].into_iter().flatten() {
        r = r.with_header(h);
    }
    let _ = request.respond(r);
}
