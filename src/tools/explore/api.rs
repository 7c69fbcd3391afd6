//! The explorer's endpoints as plain functions of a parsed request: no sockets here, so every
//! answer (and every refusal) is tested without a network.
//!
//! Every request needs the token (`?token=`, else 403, the page included); a BSDF comes as a
//! string (`s=`) and is imported by the string importer only after [`trusted_bsdf`] has
//! refused anything that could name a file (`@FILE`, `FILE.fit:M`, a model with a file-name
//! parameter), unless it is one of the BSDFs the user gave on the command line; files are
//! only ever chosen by index among those the user named (`--envmap`).

use super::State;
use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::math::DVec3;
use serde_json::json;
use std::collections::HashMap;

/// Longest request target (path and query) taken, in bytes.
pub const MAX_URL: usize = 16 * 1024;
/// Longest request body taken, in bytes.
pub const MAX_BODY: usize = 64 * 1024;
/// Largest sphere image (a side, in pixels) the explorer renders.
pub const MAX_SIDE: usize = 1024;
/// Most points of a polar plot.
pub const MAX_POLAR: usize = 4096;
/// Most progressive passes of an environment-lit image.
pub const MAX_PASSES: u64 = 256;

/// An answer: status, content type, body.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    pub status: u16,
    pub content_type: &'static str,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn json(v: serde_json::Value) -> Reply {
        Reply {
            status: 200,
            content_type: "application/json",
            body: v.to_string().into_bytes(),
        }
    }
    /// A refusal with a message (4xx) as JSON `{"error": ...}`.
    pub fn error(status: u16, message: impl Into<String>) -> Reply {
        Reply {
            status,
            content_type: "application/json",
            body: json!({ "error": message.into() }).to_string().into_bytes(),
        }
    }
}

/// A request as the handlers see it.
pub struct Request<'a> {
    pub method: &'a str,
    pub path: &'a str,
    pub query: HashMap<String, String>,
}

/// Split and decode a request target `path?query`; `None` when it is malformed (bad
/// percent-encoding, not UTF-8, a repeated key).
pub fn parse_target(target: &str) -> Option<(&str, HashMap<String, String>)> {
    let (path, q) = target.split_once('?').unwrap_or((target, ""));
    let mut query = HashMap::new();
    for pair in q.split('&').filter(|p| !p.is_empty()) {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        if query.insert(decode(k)?, decode(v)?).is_some() {
            return None;
        }
    }
    Some((path, query))
}

/// Percent-decoding (and `+` for a blank) into UTF-8.
fn decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut k = 0;
    while k < b.len() {
        match b[k] {
            b'%' => {
                let hex = std::str::from_utf8(b.get(k + 1..k + 3)?).ok()?;
                out.push(u8::from_str_radix(hex, 16).ok()?);
                k += 3;
            }
            b'+' => {
                out.push(b' ');
                k += 1;
            }
            c => {
                out.push(c);
                k += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

/// Compare the token in constant time (for its length).
pub fn token_matches(given: Option<&String>, token: &str) -> bool {
    let Some(g) = given else { return false };
    g.len() == token.len()
        && g.bytes()
            .zip(token.bytes())
            .fold(0u8, |acc, (a, b)| acc | (a ^ b))
            == 0
}

/// Answer a request (the token already checked).
pub fn handle(state: &State, req: &Request) -> Reply {
    match (req.method, req.path) {
        ("GET", "/") => Reply {
            status: 200,
            content_type: "text/html; charset=utf-8",
            body: super::page::html(&state.token).into_bytes(),
        },
        ("GET", "/api/models") => models(),
        ("GET", "/api/session") => session(state),
        ("GET", "/api/bsdf") => with_bsdf(state, req, |b| {
            Ok(Reply::json(
                json!({ "string": crate::bsdf::to_bsdf_string(b) }),
            ))
        }),
        ("GET", "/api/sphere") => with_bsdf(state, req, |b| sphere(req, b)),
        ("GET", "/api/env") => with_bsdf(state, req, |b| env(state, req, b)),
        ("GET", "/api/polar") => with_bsdf(state, req, |b| polar(req, b)),
        (
            _,
            "/" | "/api/models" | "/api/session" | "/api/bsdf" | "/api/sphere" | "/api/env"
            | "/api/polar",
        ) => Reply::error(405, format!("{} is not allowed here", req.method)),
        _ => Reply::error(404, "no such page"),
    }
}

/// The registry's models and their parameters, for the sliders.
fn models() -> Reply {
    let Ok(reg) = crate::registry::Registry::global() else {
        return Reply::error(500, "the model registry is inconsistent");
    };
    let list: Vec<_> = reg
        .models()
        .iter()
        .filter(|m| !m.takes_children && m.params.iter().all(|p| p.default.is_some()))
        .map(|m| {
            let params: Vec<_> = m.params.iter().map(param_json).collect();
            json!({ "name": m.name, "description": m.description, "params": params })
        })
        .collect();
    Reply::json(json!({ "models": list }))
}

/// A parameter's kind, default and bounds as numbers (a slider's range).
fn param_json(p: &crate::params::ParamSpec) -> serde_json::Value {
    let nums = |v: &Option<crate::params::ParamValue>| v.as_ref().map(numbers);
    json!({
        "name": p.name,
        "kind": format!("{:?}", p.kind),
        "default": nums(&p.default),
        "lower": nums(&p.lower),
        "upper": nums(&p.upper),
        "typical": p.typical,
        "description": p.description,
    })
}

/// The numbers of a value (empty for text and flags, which the sliders leave alone).
fn numbers(v: &crate::params::ParamValue) -> Vec<f64> {
    use crate::params::ParamValue as V;
    match v {
        V::Scalar(x) => vec![*x],
        V::Vec2(a) | V::Complex(a) => a.to_vec(),
        V::Rgb(a) => a.to_vec(),
        V::ComplexRgb(a) | V::RgbPair(a) => a.iter().flatten().copied().collect(),
        _ => vec![],
    }
}

/// What the command line gave: the BSDFs (as strings) and the environment maps' names.
fn session(state: &State) -> Reply {
    let maps: Vec<&str> = state.maps.iter().map(|m| m.name()).collect();
    Reply::json(json!({
        "bsdfs": state.bsdfs,
        "maps": maps,
        "fits": state.fit_materials(),
        "limits": { "side": MAX_SIDE, "polar": MAX_POLAR, "passes": MAX_PASSES },
    }))
}

/// Whether a BSDF string may be imported for a request: one the user gave on the command
/// line, or one that cannot name a file.
pub fn trusted_bsdf(state: &State, s: &str) -> Result<(), String> {
    if state.bsdfs.iter().any(|b| b == s) {
        return Ok(());
    }
    if s.trim_start().starts_with('@') || crate::fits::parse_reference(s).is_some() {
        return Err(
            "the explorer reads no files named in a request; give them on the command line".into(),
        );
    }
    let lower = s.to_ascii_lowercase();
    for m in file_models() {
        if lower.contains(&m.to_ascii_lowercase()) {
            return Err(format!(
                "{m} reads a file: give its BSDF on the command line (`bbm explore '{m}(...)'`)"
            ));
        }
    }
    Ok(())
}

/// The models with a file-name (text) parameter.
fn file_models() -> Vec<&'static str> {
    let Ok(reg) = crate::registry::Registry::global() else {
        return vec![];
    };
    reg.models()
        .iter()
        .filter(|m| {
            m.params
                .iter()
                .any(|p| p.kind == crate::params::ParamKind::Text)
        })
        .map(|m| m.name)
        .collect()
}

/// Import the request's BSDF (`s=`, or `fit=FILE:MATERIAL` of a shipped fit file) and answer
/// with `f`; 400 with the importer's message when it does not import.
fn with_bsdf(
    state: &State,
    req: &Request,
    f: impl FnOnce(&dyn Bsdf) -> Result<Reply, String>,
) -> Reply {
    let bsdf = match import(state, req) {
        Ok(b) => b,
        Err(e) => return Reply::error(400, e),
    };
    f(bsdf.as_ref()).unwrap_or_else(|e| Reply::error(400, e))
}

fn import(state: &State, req: &Request) -> Result<std::sync::Arc<dyn Bsdf>, String> {
    if let Some(fit) = req.query.get("fit") {
        return state.fit_bsdf(fit);
    }
    let s = req.query.get("s").ok_or("no BSDF (`s=`) in the request")?;
    if s.len() > MAX_BODY {
        return Err(format!(
            "a BSDF string of {} bytes (at most {MAX_BODY})",
            s.len()
        ));
    }
    trusted_bsdf(state, s)?;
    state.bsdf(s)
}

/// A query number in a range, or its default.
fn number(req: &Request, key: &str, default: f64, lo: f64, hi: f64) -> Result<f64, String> {
    let Some(v) = req.query.get(key) else {
        return Ok(default);
    };
    let x: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{key}` is not a number"))?;
    if !(lo..=hi).contains(&x) {
        return Err(format!("`{key}` = {x} is outside [{lo}, {hi}]"));
    }
    Ok(x)
}

/// The sphere under a directional light (`lx, ly, lz`, camera space), `size` pixels a side,
/// as a PNG with exposure 2^`stops`.
fn sphere(req: &Request, b: &dyn Bsdf) -> Result<Reply, String> {
    let side = number(req, "size", 256.0, 1.0, MAX_SIDE as f64)? as usize;
    let l = DVec3::new(
        number(req, "lx", 0.0, -1e6, 1e6)?,
        number(req, "ly", 0.0, -1e6, 1e6)?,
        number(req, "lz", 1.0, -1e6, 1e6)?,
    );
    let light = crate::math::normalize_safely(l).ok_or("the light direction is zero")?;
    let opts = crate::tools::render::RenderOptions {
        width: side,
        height: side,
        light,
    };
    let img =
        crate::tools::render::render_sphere(b, &opts, &crate::tools::progress::Progress::hidden());
    png(&img, number(req, "stops", 0.0, -40.0, 40.0)?)
}

/// The environment-lit sphere: pass `pass` averaged with the passes before it (kept per
/// image), as a PNG.
fn env(state: &State, req: &Request, b: &dyn Bsdf) -> Result<Reply, String> {
    let side = number(req, "size", 256.0, 1.0, MAX_SIDE as f64)? as usize;
    let spp = number(req, "spp", 4.0, 1.0, 64.0)? as u32;
    let map = number(
        req,
        "map",
        0.0,
        0.0,
        state.maps.len().saturating_sub(1) as f64,
    )? as usize;
    let pass = number(req, "pass", 0.0, 0.0, (MAX_PASSES - 1) as f64)? as u64;
    let env = state.maps.get(map).ok_or("no such environment map")?;
    let opts = crate::tools::render_env::EnvRenderOptions {
        width: side,
        height: side,
        spp,
    };
    let key = format!("{}|{map}|{side}|{spp}", crate::bsdf::to_bsdf_string(b));
    let img = state.accumulate(&key, pass, |p| {
        crate::tools::render_env::render_env(
            b,
            env,
            &opts,
            1,
            p,
            &crate::tools::progress::Progress::hidden(),
        )
    });
    png(&img, number(req, "stops", 0.0, -40.0, 40.0)?)
}

/// The in-plane polar plot: for light at θ_i = `theta` degrees on the −x side of the normal,
/// eval(i, o)·cos θ_i for `n` out directions o from −90° to 90° in the x-z plane (what a
/// render-sphere pixel with that light and view shows).
fn polar(req: &Request, b: &dyn Bsdf) -> Result<Reply, String> {
    let theta = number(req, "theta", 45.0, 0.0, 90.0)?.to_radians();
    let n = number(req, "n", 181.0, 2.0, MAX_POLAR as f64)? as usize;
    let wi = DVec3::new(-theta.sin(), 0.0, theta.cos());
    let angles: Vec<f64> = (0..n)
        .map(|k| -90.0 + 180.0 * k as f64 / (n - 1) as f64)
        .collect();
    let wo: Vec<DVec3> = angles
        .iter()
        .map(|a| {
            let t = a.to_radians();
            DVec3::new(t.sin(), 0.0, t.cos())
        })
        .collect();
    let mut f = vec![crate::Spectrum::ZERO; n];
    b.eval_batch(
        &vec![wi; n],
        &wo,
        Component::ALL,
        TransportMode::Radiance,
        &mut f,
    );
    let values: Vec<[f64; 3]> = f.iter().map(|v| (*v * wi.z).0).collect();
    Ok(Reply::json(json!({ "angles": angles, "values": values })))
}

/// A linear image as an sRGB PNG, values times 2^stops.
fn png(img: &crate::image::Image, stops: f64) -> Result<Reply, String> {
    let k = stops.exp2();
    let rgb: Vec<u8> = img
        .pixels()
        .iter()
        .flat_map(|p| p.map(|v| crate::image::srgb8(v * k)))
        .collect();
    let body = crate::image::png_bytes(img.width(), img.height(), &rgb, None)
        .map_err(|e| e.to_string())?;
    Ok(Reply {
        status: 200,
        content_type: "image/png",
        body,
    })
}
