//! The direction pairs a loss sums over, each with its solid-angle measure.
//!
//! - [`DirectionSet::Bbm`]: BBM's `spherical_linearizer` (`linearizer/spherical_linearizer.h`),
//!   a regular grid in (φ, θ) for the incident and for the outgoing direction. With n samples
//!   in φ and m in θ over [0, 2π) × [0, π/2]: φ_k = k·2π/n, θ_j = j·(π/2)/max(m − 1, 1) (both
//!   ends included); index order in-φ, in-θ, out-φ, out-θ (out-θ fastest); coordinates below
//!   f32's epsilon in magnitude are set to 0, as BBM does in its float build. The measure of a
//!   pair is sin θi · sin θo (the grid's Jacobian), though BBM's losses apply their own weights.
//! - [`DirectionSet::Merl`]: the cells of MERL's half/difference table (90 θh × 90 θd × 180 φd,
//!   θh warped as √θh), one pair per cell at its corner (the direction the reader maps back to
//!   the cell, [`crate::models::merl::directions`]); cells whose corner lies below the horizon
//!   are left out. The measure is the cell's exact solid angle in (ωi, ωo) up to the constant
//!   2π of φh: dωi dωo = 4 cos θd dωh dωd, so w = 2 [sin²θd]ᵥᵛ⁺¹ · [−cos θh]ᵤᵘ⁺¹ · π/180.
//!   A stride per axis subsamples the table.
//! - [`DirectionSet::Stratified`]: n × n jittered strata uniform in solid angle (in cos θ and φ)
//!   for the incident and for the outgoing direction, every incident with every outgoing one;
//!   the jitter comes from one seeded stream per incident stratum row. Every pair has the same
//!   measure (2π/n²)².

use crate::math::DVec3;
use crate::models::merl;
use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// A grid or sampling scheme of direction pairs.
#[derive(Clone, Debug, PartialEq)]
pub enum DirectionSet {
    /// BBM's spherical grid: (φ, θ) counts for in and out.
    Bbm { inc: [usize; 2], out: [usize; 2] },
    /// MERL's half/difference table, every `stride`-th cell along θh, θd and φd.
    Merl { stride: [usize; 3] },
    /// n × n strata per direction, jittered from `seed`.
    Stratified { n: usize, seed: u64 },
}

/// Direction pairs with their measure.
#[derive(Clone, Debug, Default)]
pub struct Samples {
    pub wi: Vec<DVec3>,
    pub wo: Vec<DVec3>,
    pub measure: Vec<f64>,
    /// For MERL's grid: the table index of each pair (to read a Merl reference directly).
    pub merl_index: Option<Vec<usize>>,
}

impl Samples {
    pub fn len(&self) -> usize {
        self.wi.len()
    }
    pub fn is_empty(&self) -> bool {
        self.wi.is_empty()
    }
    fn push(&mut self, wi: DVec3, wo: DVec3, w: f64) {
        self.wi.push(wi);
        self.wo.push(wo);
        self.measure.push(w);
    }
    /// Keep the pairs for which `keep` is true.
    pub fn retain(&mut self, keep: impl Fn(DVec3, DVec3) -> bool) {
        let mut out = Samples {
            merl_index: self.merl_index.as_ref().map(|_| vec![]),
            ..Samples::default()
        };
        for k in 0..self.len() {
            if keep(self.wi[k], self.wo[k]) {
                out.push(self.wi[k], self.wo[k], self.measure[k]);
                if let (Some(dst), Some(src)) = (&mut out.merl_index, &self.merl_index) {
                    dst.push(src[k]);
                }
            }
        }
        *self = out;
    }
}

/// The largest number of pairs a set may have (bounds memory: ~60 bytes a pair).
pub const MAX_SAMPLES: usize = 50_000_000;

impl DirectionSet {
    /// Number of pairs before any filtering (for validation).
    pub fn size(&self) -> u128 {
        match *self {
            DirectionSet::Bbm { inc, out } => {
                inc[0] as u128 * inc[1] as u128 * out[0] as u128 * out[1] as u128
            }
            DirectionSet::Merl { stride } => merl::DIMS
                .iter()
                .zip(stride)
                .map(|(&d, s)| d.div_ceil(s.max(1)) as u128)
                .product(),
            DirectionSet::Stratified { n, .. } => (n as u128).pow(4),
        }
    }

    /// The pairs.
    pub fn samples(&self) -> Samples {
        match *self {
            DirectionSet::Bbm { inc, out } => bbm_grid(inc, out),
            DirectionSet::Merl { stride } => merl_grid(stride),
            DirectionSet::Stratified { n, seed } => stratified(n, seed),
        }
    }

    pub fn describe(&self) -> String {
        match self {
            DirectionSet::Bbm { inc, out } => format!(
                "BBM's spherical grid, in {}x{} (phi x theta), out {}x{}",
                inc[0], inc[1], out[0], out[1]
            ),
            DirectionSet::Merl { stride } => format!(
                "MERL's half/difference grid, stride {},{},{}",
                stride[0], stride[1], stride[2]
            ),
            DirectionSet::Stratified { n, seed } => {
                format!("stratified {n}x{n} per direction (seed {seed})")
            }
        }
    }
}

/// BBM's `spherical::convert(phi, theta)`, with its round-off clean-up.
fn bbm_direction(phi: f64, theta: f64) -> DVec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let eps = f32::EPSILON as f64;
    let clean = |v: f64| if v.abs() < eps { 0.0 } else { v };
    DVec3::new(clean(cp * st), clean(sp * st), clean(ct))
}

fn bbm_angles(n: [usize; 2]) -> Vec<(f64, f64)> {
    let steps = [n[0] as f64, (n[1].max(2) - 1) as f64];
    let mut out = vec![];
    for i in 0..n[0] {
        for j in 0..n[1] {
            out.push((
                i as f64 * 2.0 * PI / steps[0],
                j as f64 * (PI / 2.0) / steps[1],
            ));
        }
    }
    out
}

fn bbm_grid(inc: [usize; 2], out: [usize; 2]) -> Samples {
    let (a, b) = (bbm_angles(inc), bbm_angles(out));
    let mut s = Samples::default();
    for &(pi, ti) in &a {
        let wi = bbm_direction(pi, ti);
        for &(po, to) in &b {
            let wo = bbm_direction(po, to);
            s.push(wi, wo, sin_theta(wi) * sin_theta(wo));
        }
    }
    s
}

/// BBM's `spherical::sinTheta`: √max(1 − z², 0).
pub fn sin_theta(v: DVec3) -> f64 {
    (1.0 - v.z * v.z).max(0.0).sqrt()
}

fn merl_grid(stride: [usize; 3]) -> Samples {
    let [nh, nd, np] = merl::DIMS;
    let theta_h = |u: usize| (u as f64 / nh as f64).powi(2) * PI / 2.0;
    let theta_d = |v: usize| v as f64 / nd as f64 * PI / 2.0;
    let mut s = Samples {
        merl_index: Some(vec![]),
        ..Samples::default()
    };
    let st = stride.map(|x| x.max(1));
    for u in (0..nh).step_by(st[0]) {
        let wh = theta_h(u).cos() - theta_h((u + st[0]).min(nh)).cos();
        for v in (0..nd).step_by(st[1]) {
            let (a, b) = (theta_d(v).sin(), theta_d((v + st[1]).min(nd)).sin());
            let wd = 2.0 * (b * b - a * a);
            for p in (0..np).step_by(st[2]) {
                let k = (u * nd + v) * np + p;
                let (wi, wo) = merl::directions(k);
                if wi.z < 0.0 || wo.z < 0.0 {
                    continue;
                }
                let wp = PI / np as f64 * st[2] as f64;
                s.push(wi, wo, wh * wd * wp);
                if let Some(idx) = &mut s.merl_index {
                    idx.push(k);
                }
            }
        }
    }
    s
}

fn stratified_hemisphere(n: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(n * n);
    for a in 0..n {
        for b in 0..n {
            let z = (a as f64 + rng.gen::<f64>()) / n as f64;
            let phi = 2.0 * PI * (b as f64 + rng.gen::<f64>()) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            out.push(DVec3::new(r * phi.cos(), r * phi.sin(), z));
        }
    }
    out
}

fn stratified(n: usize, seed: u64) -> Samples {
    let mut rng = crate::stream::for_fit_directions(seed);
    let inc = stratified_hemisphere(n, &mut rng);
    let out = stratified_hemisphere(n, &mut rng);
    let w = (2.0 * PI / (n * n) as f64).powi(2);
    let mut s = Samples::default();
    for &wi in &inc {
        for &wo in &out {
            s.push(wi, wo, w);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bbm_grid_follows_the_spherical_linearizer() {
        let s = DirectionSet::Bbm {
            inc: [4, 3],
            out: [1, 2],
        }
        .samples();
        assert_eq!(s.len(), 24);
        // Index order: in-φ, in-θ, out-φ, out-θ (fastest).
        assert_eq!(s.wi[0], DVec3::Z);
        assert_eq!(s.wo[0], DVec3::Z);
        assert_eq!(s.wo[1], DVec3::X); // θ = π/2, cos rounds to 0
        let t = PI / 4.0;
        assert!((s.wi[2] - DVec3::new(t.sin(), 0.0, t.cos())).length() < 1e-15);
        // in-φ = π/2 for the second block of 6: x rounds to 0.
        assert_eq!(s.wi[6 + 4].x, 0.0);
        assert!(s.wi.iter().chain(&s.wo).all(|v| v.z >= 0.0));
    }

    #[test]
    fn merl_grid_measure_sums_to_the_pair_solid_angle() {
        // ∫∫ dωi dωo over both hemispheres = (2π)², and the grid omits φh's 2π and the
        // below-horizon half of the table's domain, so the sum is a fixed fraction of it.
        let s = DirectionSet::Merl { stride: [1, 1, 1] }.samples();
        let total: f64 = s.measure.iter().sum();
        let all = 1.0 * 2.0 * PI; // every cell, horizon or not: Σ[−cos θh]·Σ2[sin²θd]·Σπ/180
        assert!(total < all && total > 0.25 * all, "{total} vs {all}");
        let idx = s.merl_index.as_ref().unwrap();
        for k in (0..s.len()).step_by(997) {
            if (idx[k] / 180) % 90 != 0 {
                assert_eq!(merl::index(s.wi[k], s.wo[k]), Some(idx[k]));
            }
        }
        let coarse = DirectionSet::Merl { stride: [2, 3, 4] }.samples();
        let ct: f64 = coarse.measure.iter().sum();
        assert!((ct / total - 1.0).abs() < 0.1, "{ct} vs {total}");
    }

    #[test]
    fn stratified_set_is_deterministic_and_covers_the_hemisphere() {
        let a = DirectionSet::Stratified { n: 4, seed: 3 }.samples();
        let b = DirectionSet::Stratified { n: 4, seed: 3 }.samples();
        let c = DirectionSet::Stratified { n: 4, seed: 4 }.samples();
        assert_eq!(a.wi, b.wi);
        assert_ne!(a.wi, c.wi);
        assert_eq!(a.len(), 256);
        let total: f64 = a.measure.iter().sum();
        assert!((total - 4.0 * PI * PI).abs() < 1e-9);
        assert!(a
            .wi
            .iter()
            .all(|v| v.z > 0.0 && (v.length() - 1.0).abs() < 1e-12));
    }
}
