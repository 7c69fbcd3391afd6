//! Tabulated half-vector sampler (BBM's `ndf_sampler<M, 90, 1>`), shared by the He family
//! and Merl: importance sampling for an isotropic model whose NDF has no closed-form sampler.
//!
//! The model's *backscatter pseudo-NDF* D_bs(h) = Σ_rgb f(h, h) (the model evaluated with
//! in = out = h) is tabulated at θ_i = (i/90)²·π/2, i = 0..89 (φ = 0, the model is assumed
//! isotropic). Bin i covers u ∈ [i, i+1) of the warped coordinate u = 90·√(θ/(π/2)); its mass
//! is m_i ∝ D_bs(θ_i)·sin θ′_i·√θ′_i with θ′_i = ((i+1)/90)²·π/2, normalised to Σ m_i = 1.
//!
//! Sampling (as BBM): pick a bin from the CDF with ξ0, draw a tent offset in [−1, 1] around the
//! bin centre i + ½ (so the density in u is the piecewise-linear interpolation of the masses
//! between bin centres), fold u < 0 and θ > π/2 back, take φ = 2πξ1, and reflect `wo` about
//! the half vector: wi = 2(wo·h)h − wo. The pdf is p_ω(h)/(4 wo·h) with
//!
//! p_ω(h) = Σ_{u ↦ θ_h} p_u(u) / (dθ/du · 2π sin θ_h), dθ/du = π u/8100 = √(2πθ)/90,
//!
//! summed over every u that maps to θ_h (the two folds included).
//!
//! Differences from BBM (docs/deviations.md, "Tabulated sampler"):
//! * BBM's Jacobian is √θ·(π²/4)/90 instead of √(2πθ)/90, so its pdf is 4√(2π)/π² = 1.01589×
//!   too large; bbm uses the exact one, and also counts the folded tail of the last bin, which
//!   BBM's pdf ignores (it holds m_89 constant up to u = 90).
//! * BBM's pdf is 0 for θ_h ≲ 7.8e-5, and its density near h = ẑ is unbounded (the folded
//!   tent has a constant density in u near 0 while dθ/du → 0). bbm redistributes the mass of
//!   the cap u < ½ (θ_h < 4.8e-5 rad) with density ∝ u³, which is what a smooth NDF gives
//!   there, so the pdf is finite and nonzero at h = ẑ. Outside that cap the sampled directions
//!   are BBM's, for the same (ξ0, ξ1).
//! * A component without energy (an all-zero table) gives no sample and pdf 0, not NaN. A bin
//!   holding less than 1e-30 of the table's mass is empty (density 0 there), so ξ0 = 0 never
//!   draws a direction of vanishing density; the CDF is the running sum divided by the total,
//!   so it reaches exactly 1 where the rest is below an ulp and ξ0 = 1 − 2⁻⁵³ draws from the
//!   last bins that matter, not from a far one of negligible mass.
//! * The sample's component is `SPECULAR` (the tables sample the specular half-vector
//!   distribution), not the requested component as in BBM.
//! * No model uses the unit in its maths, so one table per component serves both units
//!   (BBM keeps one per (component, unit) pair, with identical contents).
//! * bbm's models are immutable, so a table is built once per model instance, on first use,
//!   thread-safely (OnceLock), never per sample.
//!
//! The table and the density are written over bbm's number type: a model over dual numbers
//! builds its table from its values with derivatives (the same nodes and order, so the f64
//! table is bit for bit the sampler's), and the pdf carries the derivatives of the
//! normalised masses and of the interpolation weight; sampling stays on f64.

// NaN-safe tests (`!(x > 0.0)` is true for NaN) are deliberate here.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::prelude::*;
use std::sync::OnceLock;

/// Number of θ bins (BBM's samplesTheta).
pub const BINS: usize = 90;

/// Relative mass below which a bin counts as empty.
pub const NEGLIGIBLE_MASS: f64 = 1e-30;
const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// θ at the warped coordinate u: (u/90)²·π/2.
#[inline]
fn theta_of_u(u: f64) -> f64 {
    let s = u / BINS as f64;
    s * s * HALF_PI
}

/// θ of a direction as [`spherical::theta`] computes it, over any number type (the sign of
/// the −0 case aside, which gives the same |v − ẑ|).
#[inline(always)]
fn theta_of<T: Real>(v: V3<T>) -> T {
    let s = T::select(v.z.lt(0.0), T::from(-1.0), T::from(1.0));
    let d = V3::new(v.x, v.y, v.z - s);
    let t = (d.length() * 0.5).min(T::from(1.0)).asin() * 2.0;
    T::select(v.z.ge(0.0), t, T::from(PI) - t)
}

/// The warped coordinate of θ: 90·√(θ/(π/2)).
#[inline(always)]
fn u_of_theta<T: Real>(theta: T) -> T {
    (theta / HALF_PI).safe_sqrt() * BINS as f64
}

/// dθ/du = π u / 8100.
#[inline(always)]
fn dtheta_du<T: Real>(u: T) -> T {
    u * PI / (BINS * BINS) as f64
}

/// One normalised table of the backscatter pseudo-NDF, over the number type `T` (f64 for
/// sampling and values; over dual numbers the masses carry the derivatives of the model's
/// values they are built from, for the pdf's derivative).
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedNdf<T = f64> {
    /// Bin masses m_i, Σ = 1.
    mass: [T; BINS],
    /// Cumulative masses; cdf[89] = 1.
    cdf: [T; BINS],
}

impl TabulatedNdf {
    /// Tabulate `d` (the backscatter pseudo-NDF, evaluated at unit half vectors with φ = 0).
    /// Non-finite or negative values count as 0. `None` when the table has no energy.
    pub fn build(d: impl Fn(DVec3) -> f64) -> Option<Self> {
        Self::build_of(|h: V3<f64>| d(h.into()))
    }
}

impl<T: Real> TabulatedNdf<T> {
    /// [`TabulatedNdf::build`] over `T`: the same nodes, operations and order, so the f64
    /// table is the same bit for bit. Whether the table has energy, and which bins are
    /// negligible, is decided on the values.
    pub fn build_of(d: impl Fn(V3<T>) -> T) -> Option<Self> {
        let zero = T::from(0.0);
        let mut mass = [zero; BINS];
        for (i, m) in mass.iter_mut().enumerate() {
            let h = spherical::from_angles(0.0, theta_of_u(i as f64));
            let v = d(V3::new(T::from(h.x), T::from(h.y), T::from(h.z)));
            let end = theta_of_u((i + 1) as f64);
            let v = T::select(v.is_finite() & v.gt(0.0), v, zero);
            *m = v * end.sin() * end.sqrt();
        }
        let total = mass.iter().fold(zero, |a, &b| a + b);
        if !(total.value().is_finite() && total.value() > 0.0) {
            return None;
        }
        // A bin of negligible mass (below NEGLIGIBLE_MASS of the total) is empty: no u drawn
        // at random lands there, and sampling it at ξ0 = 0 would give a direction whose
        // density vanishes.
        for m in &mut mass {
            *m = T::select(m.lt(total * NEGLIGIBLE_MASS), zero, *m);
        }
        let total = mass.iter().fold(zero, |a, &b| a + b);
        // The running sums divided by the total (not sums of divided masses): the CDF reaches
        // exactly 1 where the remaining bins hold less than an ulp, so ξ0 near 1 never lands
        // in a far bin of negligible mass that rounding left a gap for.
        let mut cdf = [zero; BINS];
        let mut acc = zero;
        for i in 0..BINS {
            acc += mass[i];
            cdf[i] = acc / total;
            mass[i] /= total;
        }
        cdf[BINS - 1] = T::from(1.0);
        Some(TabulatedNdf { mass, cdf })
    }

    /// The bin masses (Σ = 1).
    pub fn masses(&self) -> &[T; BINS] {
        &self.mass
    }

    /// Density of the warped coordinate u ∈ [0, 90.5] (after folding negative u): the
    /// masses interpolated linearly between bin centres (the bin is picked by the value, a
    /// table lookup; the weight carries u's derivative).
    #[inline(always)]
    fn density_u(&self, u: T) -> T {
        let cap = u.lt(0.5);
        let zero = T::from(0.0);
        // Cap: 32·m_0·u³ carries the mass m_0/2 of |u| < ½.
        let in_cap = if cap.any() {
            self.mass[0] * 32.0 * u * u * u
        } else {
            zero
        };
        if cap.all() {
            return in_cap;
        }
        let t = u - 0.5;
        let k = t.value().floor();
        let w = t - k;
        let k = k as usize;
        let linear = if k >= BINS {
            zero
        } else {
            let hi = if k + 1 < BINS { self.mass[k + 1] } else { zero };
            self.mass[k] * (T::from(1.0) - w) + hi * w
        };
        T::select(cap, in_cap, linear)
    }

    /// Solid-angle density of the half vector `h` (h.z ≥ 0 expected; 0 below the horizon).
    pub fn pdf_half_of(&self, h: V3<T>) -> T {
        let above = h.z.ge(0.0);
        if !above.any() {
            return T::from(0.0);
        }
        let theta = theta_of(h).min(T::from(HALF_PI));
        let u = u_of_theta(theta).min(T::from(BINS as f64));
        // Density in θ from the direct preimage u and the folded one u₂ (θ > π/2 mirrored).
        // In the cap u < ½: 32 m_0 u³ / (π u/8100) / (2π sin θ), written without the 0/0 at
        // θ = 0: u² = 8100·2θ/π, so p_ω = 32·8100²·m_0/π³ · θ/sin θ.
        let cap = u.lt(0.5);
        let in_cap = if cap.any() {
            let near_pole = theta.lt(1e-4);
            let ratio = T::select(near_pole, theta * theta / 6.0 + 1.0, theta / theta.sin());
            self.mass[0] * (32.0 * 8100.0 * 8100.0) / (PI * PI * PI) * ratio
        } else {
            T::from(0.0)
        };
        if cap.all() {
            return T::select(above, in_cap, T::from(0.0));
        }
        let direct = self.density_u(u) / dtheta_du(u);
        let u2 = u_of_theta(T::from(PI) - theta);
        let near = u2.le(BINS as f64 + 0.5);
        let folded = if near.any() {
            T::select(near, self.density_u(u2) / dtheta_du(u2), T::from(0.0))
        } else {
            T::from(0.0)
        };
        let p = (direct + folded) / (theta.sin() * (2.0 * PI));
        T::select(above, T::select(cap, in_cap, p), T::from(0.0))
    }

    /// Solid-angle density of [`TabulatedNdf::sample`]: p_ω(h)/(4 wo·h), 0 unless wi and wo
    /// are strictly above the horizon.
    pub fn pdf_of(&self, wi: V3<T>, wo: V3<T>) -> T {
        let zero = T::from(0.0);
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        if !above.any() {
            return zero;
        }
        let h = wi.halfway(wo);
        let c = wo.dot(h).abs();
        let valid = above & c.gt(0.0);
        if !valid.any() {
            return zero;
        }
        let p = saturate(self.pdf_half_of(h) / (c * 4.0));
        // p.eq(p): not NaN.
        T::select(valid & p.eq(p), p, zero)
    }
}

impl TabulatedNdf {
    /// Draw the warped coordinate u ∈ [0, 90.5] (after the fold of negative u and the
    /// cap remap) from ξ0.
    fn sample_u(&self, xi: f64) -> f64 {
        // First bin whose CDF reaches ξ0, skipping empty bins (ξ0 = 0 would otherwise pick
        // an empty first bin and divide by its zero mass).
        let mut idx = self.cdf.partition_point(|&c| c < xi).min(BINS - 1);
        while self.mass[idx] == 0.0 && idx < BINS - 1 {
            idx += 1;
        }
        let prev = if idx == 0 { 0.0 } else { self.cdf[idx - 1] };
        let rho = ((xi - prev) / self.mass[idx]).clamp(0.0, 1.0);
        // Tent offset in [−1, 1]: inverse of the tent CDF.
        let t = (rho - 0.5).abs();
        let delta = 1.0 - safe_sqrt(1.0 - 2.0 * t);
        let u = idx as f64 + 0.5 + sign(rho - 0.5) * delta;
        let a = u.abs();
        if a < 0.5 {
            // The folded tent is uniform on |u| < ½; give this cap the density ∝ u³ instead
            // (finite pdf at the pole): |u| = ½·s with s uniform → u = ½·s^¼.
            0.5 * (2.0 * a).sqrt().sqrt()
        } else {
            a
        }
    }

    /// Solid-angle density of the half vector `h` (h.z ≥ 0 expected; 0 below the horizon).
    pub fn pdf_half(&self, h: DVec3) -> f64 {
        self.pdf_half_of(h.into())
    }

    /// Draw a half vector from (ξ0, ξ1).
    pub fn sample_half(&self, u: [f64; 2]) -> DVec3 {
        let mut theta = theta_of_u(self.sample_u(u[0]));
        if theta > HALF_PI {
            theta = PI - theta;
        }
        spherical::from_angles(2.0 * PI * u[1], theta)
    }

    /// Sample `wi` for `wo` (BBM: valid u and wo.z > 0). The direction may lie below the
    /// horizon, then with pdf 0.
    pub fn sample(&self, wo: DVec3, u: [f64; 2]) -> Option<BsdfSample> {
        if !valid_u(u) || !(wo.z > 0.0) {
            return None;
        }
        let h = self.sample_half(u);
        let wi = reflect(wo, h).normalize();
        Some(BsdfSample {
            direction: wi,
            pdf: self.pdf(wi, wo),
            component: Component::SPECULAR,
        })
    }

    /// Solid-angle density of [`TabulatedNdf::sample`]: p_ω(h)/(4 wo·h), 0 unless wi and wo
    /// are strictly above the horizon.
    pub fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.pdf_of(wi.into(), wo.into())
    }
}

/// The tables of one model instance, one per component, each built on first use, over the
/// number type `T` (a model over dual numbers builds its own, from its values with
/// derivatives).
#[derive(Debug)]
pub struct TabulatedSampler<T = f64> {
    tables: [OnceLock<Option<TabulatedNdf<T>>>; 4],
}

impl<T: Real> Default for TabulatedSampler<T> {
    fn default() -> Self {
        TabulatedSampler {
            tables: std::array::from_fn(|_| OnceLock::new()),
        }
    }
}

impl<T: Clone> Clone for TabulatedSampler<T> {
    fn clone(&self) -> Self {
        TabulatedSampler {
            tables: std::array::from_fn(|k| {
                let c = OnceLock::new();
                if let Some(t) = self.tables[k].get() {
                    let _ = c.set(t.clone());
                }
                c
            }),
        }
    }
}

impl<T: Real> TabulatedSampler<T> {
    pub fn new() -> Self {
        Self::default()
    }

    /// The table of `component`, built from `backscatter` (Σ_rgb f(h, h) for that component)
    /// the first time it is needed. `None` when the component has no energy.
    pub fn table_of(
        &self,
        component: Component,
        backscatter: impl Fn(V3<T>) -> T,
    ) -> Option<&TabulatedNdf<T>> {
        self.tables[component.bits() as usize & 3]
            .get_or_init(|| TabulatedNdf::build_of(backscatter))
            .as_ref()
    }

    /// [`TabulatedNdf::pdf_of`] with the component's table (0 without energy).
    pub fn pdf_of(
        &self,
        wi: V3<T>,
        wo: V3<T>,
        component: Component,
        backscatter: impl Fn(V3<T>) -> T,
    ) -> T {
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        if !above.any() {
            return T::from(0.0);
        }
        self.table_of(component, backscatter)
            .map_or(T::from(0.0), |t| t.pdf_of(wi, wo))
    }
}

impl TabulatedSampler {
    /// The table of `component`, built from `backscatter` (Σ_rgb f(h, h) for that component)
    /// the first time it is needed. `None` when the component has no energy.
    pub fn table(
        &self,
        component: Component,
        backscatter: impl Fn(DVec3) -> f64,
    ) -> Option<&TabulatedNdf> {
        self.table_of(component, |h: V3<f64>| backscatter(h.into()))
    }

    /// [`TabulatedNdf::sample`] with the component's table (`None` without energy).
    pub fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        component: Component,
        backscatter: impl Fn(DVec3) -> f64,
    ) -> Option<BsdfSample> {
        if !valid_u(u) || !(wo.z > 0.0) {
            return None;
        }
        self.table(component, backscatter)?.sample(wo, u)
    }

    /// [`TabulatedNdf::pdf`] with the component's table (0 without energy).
    pub fn pdf(
        &self,
        wi: DVec3,
        wo: DVec3,
        component: Component,
        backscatter: impl Fn(DVec3) -> f64,
    ) -> f64 {
        self.pdf_of(wi.into(), wo.into(), component, |h: V3<f64>| {
            backscatter(h.into())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::chi2::{Batch, Domain, Draw};
    use crate::math::cubature::Point;
    use crate::testing::{integrate, run_chi2, unit_stream, Chi2};
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A Beckmann-like backscatter NDF with roughness `a`.
    fn beckmann(a: f64) -> impl Fn(DVec3) -> f64 {
        move |h: DVec3| {
            let c2 = h.z * h.z;
            if c2 <= 0.0 {
                return 0.0;
            }
            (-(1.0 - c2) / (c2 * a * a)).exp() / (PI * a * a * c2 * c2)
        }
    }

    #[test]
    fn half_vector_density_integrates_to_one() {
        let t = TabulatedNdf::build(beckmann(0.3)).unwrap();
        // ∫ p_ω(h) dω over the hemisphere, with a θ grid fine enough near the pole.
        let n = 200_000;
        let mut s = 0.0;
        for i in 0..n {
            // Substitute θ = (v/90)²π/2 (v ∈ [0, 90]) so the quadrature resolves the bins.
            let v = (i as f64 + 0.5) * 90.0 / n as f64;
            let th = theta_of_u(v);
            let h = spherical::from_angles(0.0, th);
            s += t.pdf_half(h) * 2.0 * PI * th.sin() * dtheta_du(v) * (90.0 / n as f64);
        }
        assert!((s - 1.0).abs() < 1e-6, "∫p_h = {s}");
        // BBM's Jacobian π²/4 instead of √(2π) would give 1.01589: the test catches it.
    }

    #[test]
    fn pdf_integrates_to_one_for_the_normal_view() {
        let t = TabulatedNdf::build(beckmann(0.2)).unwrap();
        let s = integrate(|wi| t.pdf(wi, DVec3::Z), HALF_PI, 4000, 8);
        assert!((s - 1.0).abs() < 2e-3, "∫pdf = {s}");
        // An oblique view loses mass below the horizon but never exceeds 1.
        let wo = spherical::from_angles(0.4, 1.2);
        let s = integrate(|wi| t.pdf(wi, wo), HALF_PI, 2000, 400);
        assert!(s <= 1.0 + 2e-3 && s > 0.3, "∫pdf = {s}");
    }

    #[test]
    fn pdf_is_finite_and_nonzero_at_the_pole() {
        let t = TabulatedNdf::build(beckmann(0.2)).unwrap();
        let p0 = t.pdf_half(DVec3::Z);
        assert!(p0.is_finite() && p0 > 0.0, "{p0}");
        // Continuous inside the cap.
        let p1 = t.pdf_half(spherical::from_angles(0.0, 1e-7));
        assert!((p1 / p0 - 1.0).abs() < 1e-6);
        let wo = spherical::from_angles(0.0, 0.5);
        let wi = reflect(wo, DVec3::Z);
        assert!(t.pdf(wi, wo) > 0.0);
    }

    #[test]
    fn sample_pdf_equals_pdf_of_the_direction() {
        let t = TabulatedNdf::build(beckmann(0.4)).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let wo = spherical::from_angles(1.0, 0.7);
        for _ in 0..20_000 {
            let u = [rng.gen::<f64>(), rng.gen::<f64>()];
            let s = t.sample(wo, u).unwrap();
            let p = t.pdf(s.direction, wo);
            assert!(
                (s.pdf - p).abs() <= 1e-9 * p.max(1e-300),
                "{} vs {p}",
                s.pdf
            );
            assert_eq!(s.component, Component::SPECULAR);
            assert!((s.direction.length() - 1.0).abs() < 1e-12);
        }
        // Edge numbers are valid and give finite results.
        for u in [[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]] {
            let s = t.sample(wo, u).unwrap();
            assert!(s.pdf.is_finite() && s.direction.is_finite());
        }
        assert!(t.sample(wo, [1.5, 0.0]).is_none());
        assert!(t.sample(-wo, [0.5, 0.5]).is_none());
    }

    #[test]
    fn the_ends_of_xi_draw_from_the_bins_that_matter() {
        // Mass up to θ ≈ 0.6 rad, then a tail far below an ulp of the total: ξ0 = 1 − 2⁻⁵³
        // must stay in the main part (rounded partial sums of normalised masses stopped
        // short of 1 and sent it to the last bin), and ξ0 = 0 in its first bin.
        for (k, tail) in [1e-20, 1e-35, 0.0].into_iter().enumerate() {
            let d = move |h: DVec3| {
                let th = spherical::theta(h);
                if th < 0.6 {
                    1.0 + 0.37 * (7.0 * th + k as f64).sin()
                } else {
                    tail
                }
            };
            let t = TabulatedNdf::build(d).unwrap();
            for u1 in [0.0, 0.5, 1.0 - f64::EPSILON / 2.0] {
                let top = spherical::theta(t.sample_half([1.0 - f64::EPSILON / 2.0, u1]));
                assert!(top < 0.65, "tail {tail:e}: θ = {top} at ξ0 = 1 − 2⁻⁵³");
                let bottom = spherical::theta(t.sample_half([0.0, u1]));
                assert!(bottom < 1e-3, "tail {tail:e}: θ = {bottom} at ξ0 = 0");
            }
        }
        // A first bin of negligible mass is empty: ξ0 = 0 starts at the first that matters.
        let t = TabulatedNdf::build(|h: DVec3| if h.z > 0.9999 { 1e-200 } else { 1.0 }).unwrap();
        assert_eq!(t.masses()[0], 0.0);
    }

    /// The engine's cells for a tabulated NDF: width 2 in the warped coordinate u (resolves
    /// the table) x 4 φ cells; parameters (u, φ).
    struct WarpedDomain;

    const NU: usize = 45;
    const NP: usize = 4;

    impl Domain for WarpedDomain {
        fn cells(&self) -> usize {
            NU * NP
        }
        fn cell_of(&self, h: DVec3) -> usize {
            let u = u_of_theta(spherical::theta(h));
            let iu = ((u / 90.0 * NU as f64) as usize).min(NU - 1);
            let ip = ((spherical::phi(h) / (2.0 * PI) * NP as f64) as usize).min(NP - 1);
            iu * NP + ip
        }
        fn bounds(&self, k: usize) -> ([f64; 2], [f64; 2]) {
            let (iu, ip) = ((k / NP) as f64, (k % NP) as f64);
            let dp = 2.0 * PI / NP as f64;
            ([iu * 2.0, iu * 2.0 + 2.0], [ip * dp, ip * dp + dp])
        }
        fn map(&self, pts: &[Point], dirs: &mut Vec<DVec3>, jacobians: &mut Vec<f64>) {
            dirs.clear();
            jacobians.clear();
            for p in pts {
                let th = theta_of_u(p.x);
                dirs.push(spherical::from_angles(p.y, th));
                jacobians.push(th.sin() * dtheta_du(p.x));
            }
        }
    }

    /// The chi-square engine's test of `sampler`'s half vectors against `reference`'s pdf.
    fn chi2_half(sampler: &TabulatedNdf, reference: &TabulatedNdf, n: usize, seed: u64) -> Chi2 {
        let sample = |b: Batch, out: &mut Vec<Draw>| {
            let mut rng = unit_stream(seed, b);
            out.extend((0..b.len).map(|_| Draw::At(sampler.sample_half([rng.gen(), rng.gen()]))));
        };
        let pdf = |_: &[usize], h: &[DVec3], out: &mut [f64]| {
            for (o, &h) in out.iter_mut().zip(h) {
                *o = reference.pdf_half(h);
            }
        };
        run_chi2(&WarpedDomain, &sample, &pdf, n)
    }

    #[test]
    fn samples_follow_the_pdf() {
        let t = TabulatedNdf::build(beckmann(0.35)).unwrap();
        let r = chi2_half(&t, &t, 400_000, 11);
        assert!(r.passes(), "{r:?}");
    }

    #[test]
    fn chi_square_catches_a_wrong_density() {
        // Planted defect: samples drawn from slightly different masses (±5 %) must be told
        // apart from the pdf by the same statistic.
        let t = TabulatedNdf::build(beckmann(0.35)).unwrap();
        let m = t.mass;
        let bad = TabulatedNdf::build(|h| {
            let i = (u_of_theta(spherical::theta(h)).round() as usize).min(BINS - 1);
            let end = theta_of_u((i + 1) as f64);
            m[i] * (1.0 + 0.05 * (i as f64 / 3.0).sin()) / (end.sin() * end.sqrt())
        })
        .unwrap();
        let r = chi2_half(&bad, &t, 400_000, 11);
        assert!(r.0.confirmed, "{r:?} did not catch the wrong density");
    }

    #[test]
    fn empty_table_gives_no_sample_and_zero_pdf() {
        assert!(TabulatedNdf::build(|_| 0.0).is_none());
        assert!(TabulatedNdf::build(|_| f64::NAN).is_none());
        let s = TabulatedSampler::new();
        let wo = spherical::from_angles(0.0, 0.5);
        assert!(s
            .sample(wo, [0.3, 0.4], Component::DIFFUSE, |_| 0.0)
            .is_none());
        assert_eq!(
            s.pdf(reflect(wo, DVec3::Z), wo, Component::DIFFUSE, |_| 0.0),
            0.0
        );
        // Empty first bins: ξ0 = 0 must not divide by a zero mass.
        let t = TabulatedNdf::build(|h: DVec3| if h.z < 0.9 { 1.0 } else { 0.0 }).unwrap();
        let s = t.sample(wo, [0.0, 0.5]).unwrap();
        assert!(s.pdf.is_finite() && s.direction.is_finite());
    }

    #[test]
    fn tables_are_built_once_per_component() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let calls = AtomicUsize::new(0);
        let s = TabulatedSampler::new();
        let d = |h: DVec3| {
            calls.fetch_add(1, Ordering::Relaxed);
            beckmann(0.3)(h)
        };
        let wo = spherical::from_angles(0.0, 0.5);
        for k in 0..10 {
            s.sample(wo, [0.1 * k as f64, 0.5], Component::ALL, d);
            s.pdf(DVec3::Z, wo, Component::ALL, d);
        }
        assert_eq!(calls.load(Ordering::Relaxed), BINS);
    }

    #[test]
    fn concurrent_first_use_builds_one_table() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let calls = AtomicUsize::new(0);
        let s = TabulatedSampler::new();
        let wo = spherical::from_angles(0.0, 0.5);
        let d = |h: DVec3| {
            calls.fetch_add(1, Ordering::Relaxed);
            beckmann(0.3)(h)
        };
        let pdfs: Vec<f64> = std::thread::scope(|sc| {
            let hs: Vec<_> = (0..4)
                .map(|_| sc.spawn(|| s.pdf(reflect(wo, DVec3::Z), wo, Component::ALL, d)))
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert!(pdfs.iter().all(|&p| p == pdfs[0] && p > 0.0));
        assert_eq!(calls.load(Ordering::Relaxed), BINS);
    }
}
