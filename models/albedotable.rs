//! Directional-albedo tables of single-scattering microfacet reflection, for the
//! energy-compensation wrapper (models/energycompensated.rs; Kulla & Conty 2017, "Revisiting
//! Physically Based Shading at Imageworks", SIGGRAPH course notes).
//!
//! For an NDF family whose shape the roughness α alone sets (GGX, Beckmann) and a masking
//! term, E(μ, α) = ∫ D G /(4 i.z o.z) i.z dωi is the albedo of the lobe with Fresnel 1 for a
//! view at cosine μ, and E_avg(α) = 2 ∫₀¹ E(μ, α) μ dμ its cosine-weighted average.
//!
//! Cubature ([`directional_albedo`]): over the half vector m, E = ∫ D(m) G(i, o, m) (o·m)/o.z
//! dωm with i = o mirrored about m. For an isotropic D and o in the xz plane, i is above the
//! horizon for every azimuth of m up to the polar angle θ1 = (π/2 − θo)/2, for the azimuths
//! |φ| < φmax(θ) with cos φmax = −μ cos 2θ/(sinθo sin 2θ) up to θ2 = (π/2 + θo)/2, and never
//! beyond; so the azimuth integral runs over (−φmax, φmax) exactly, where the integrand is
//! smooth, and the polar one over pieces in τ = tan²θ/(α² + tan²θ) (which flattens the peak
//! of D; the pieces shrink geometrically towards θ1 at grazing views, where φmax closes
//! within a polar angle of the order of μ), each with the smoothstep map that removes the
//! square-root ends of φmax. Gauss-Legendre with [`NODES`] points per dimension and piece
//! gives E to about 5·10⁻⁵ (tests).
//!
//! Table ([`AlbedoTable`]): E on [`ALPHAS`] roughness values α_j = (j/(ALPHAS − 1))² (dense
//! where smooth surfaces change fastest; α = 0 is the mirror, E = 1) and, per row, [`MUS`]
//! values of v = μ(1 + 2α)/(μ + 2α), uniform in [0, 1]: E dips at views of cosine about α,
//! and in v the dip stays in place from row to row. Lookups interpolate linearly in v within
//! the two rows around α, then linearly in √α (α beyond 1 takes the last row); they stay
//! within 10⁻³ of E for α ∈ [0.05, 1], and each row is then raised by the most its
//! interpolant falls below E between grid points, so lookups do not underestimate E (a lobe
//! that adds 1 − E keeps the white furnace at or below 1; lookups overestimate E by at most
//! 2·10⁻³, tests). E_avg is the integral of the interpolated E
//! (to round-off), so a multiple-scattering lobe normalised with it integrates to exactly
//! 1 − E of the table.
//!
//! One table per (NDF type, masking type), built on first use and kept for the life of the
//! process ([`table`]: a `OnceLock` per family; the cost is measured by the `albedo table`
//! line of `cargo bench --bench albedo_table`:
//! 0.043 s on 2 threads, 1.6 times a 1024 x 1024 CookTorrance render measured beside it).

use crate::models::masking::MaskingShadowing;
use crate::models::ndf::Ndf;
use crate::prelude::*;
use std::any::TypeId;
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;
use std::sync::{Mutex, OnceLock};

/// Roughness values of the table (α = 0, (1/40)², ..., 1).
pub const ALPHAS: usize = 41;
/// Views per roughness of the table (v = 0, 1/32, ..., 1).
pub const MUS: usize = 33;
/// Gauss-Legendre nodes per dimension and piece of the cubature.
pub const NODES: usize = 24;

/// E(μ, α) on the grid and E_avg(α) per row.
#[derive(Debug, Clone)]
pub struct AlbedoTable {
    /// E at (α_j, v_k): `e[j * MUS + k]`.
    e: Vec<f64>,
    /// E_avg(α_j) of the interpolated rows.
    e_avg: Vec<f64>,
}

fn alpha_at(j: usize) -> f64 {
    (j as f64 / (ALPHAS - 1) as f64).powi(2)
}

/// The table coordinate v of the view cosine μ in the row of roughness α > 0.
fn v_of<T: Real>(alpha: f64, mu: T) -> T {
    mu * (1.0 + 2.0 * alpha) / (mu + 2.0 * alpha)
}

/// The view cosine μ of the coordinate v in the row of roughness α > 0.
fn mu_of(alpha: f64, v: f64) -> f64 {
    (v * 2.0 * alpha / ((1.0 + 2.0 * alpha) - v)).clamp(0.0, 1.0)
}

fn v_at(k: usize) -> f64 {
    k as f64 / (MUS - 1) as f64
}

/// The row j and weight t of α in the table (α clamped to [0, 1]), over any number type: t
/// carries the derivative of the interpolation weight. The cell is chosen by the value (a
/// packet type, whose lanes may fall in different cells, would need a gather here).
fn alpha_position<T: Real>(alpha: T) -> (usize, T) {
    let x = clamp_of(alpha, 0.0, 1.0).sqrt() * (ALPHAS - 1) as f64;
    let j = (x.value() as usize).min(ALPHAS - 2);
    (j, x - j as f64)
}

impl AlbedoTable {
    /// Tabulate `albedo(α, μ)` (α > 0, μ > 0; the α = 0 row is 1).
    pub fn build(albedo: impl Fn(f64, f64) -> f64 + Sync) -> AlbedoTable {
        use rayon::prelude::*;
        let e: Vec<f64> = (0..ALPHAS * MUS)
            .into_par_iter()
            .map(|n| {
                let (j, k) = (n / MUS, n % MUS);
                if j == 0 {
                    return 1.0;
                }
                let alpha = alpha_at(j);
                // μ = 0 itself has no view: E is flat there, take it just above.
                albedo(alpha, mu_of(alpha, v_at(k)).max(1e-4)).clamp(0.0, 1.0)
            })
            .collect();
        let mut t = AlbedoTable {
            e,
            e_avg: vec![0.0; ALPHAS],
        };
        t.raise_to_bound(&albedo);
        t.e_avg = (0..ALPHAS).map(|j| t.row_average(j)).collect();
        t
    }

    /// Raise each row by the most the interpolant falls below `albedo` between grid points
    /// (at the midpoints in v of its own row and of the half-way roughness to the next), so
    /// that lookups do not underestimate E: a lobe that adds 1 − E then never reflects more
    /// than the light it receives (the furnace stays at or below 1, within 2·shift).
    fn raise_to_bound(&mut self, albedo: &(impl Fn(f64, f64) -> f64 + Sync)) {
        use rayon::prelude::*;
        // Interval j lies between rows j and j + 1 (row 0, E = 1, is never below).
        let deficit: Vec<f64> = (0..ALPHAS - 1)
            .into_par_iter()
            .map(|j| {
                let a_mid = ((j as f64 + 0.5) / (ALPHAS - 1) as f64).powi(2);
                let mut worst: f64 = 0.0;
                for k in 0..MUS - 1 {
                    let v = (k as f64 + 0.5) / (MUS - 1) as f64;
                    let mut points = vec![a_mid];
                    if j > 0 {
                        points.push(alpha_at(j));
                    }
                    for a in points {
                        let mu = mu_of(a, v).max(1e-4);
                        let exact = albedo(a, mu).clamp(0.0, 1.0);
                        worst = worst.max(exact - self.e(a, mu));
                    }
                }
                worst
            })
            .collect();
        for j in 1..ALPHAS {
            let shift = deficit[j - 1].max(deficit.get(j).copied().unwrap_or(0.0));
            for x in &mut self.e[j * MUS..(j + 1) * MUS] {
                *x = (*x + shift).min(1.0);
            }
        }
    }

    /// E(μ) of row j, interpolated linearly in v, over any number type (the derivative of
    /// the interpolant; the cell chosen by the value).
    fn row<T: Real>(&self, j: usize, mu: T) -> T {
        if j == 0 {
            return T::from(1.0);
        }
        let x = v_of(alpha_at(j), clamp_of(mu, 0.0, 1.0)) * (MUS - 1) as f64;
        let k = (x.value() as usize).min(MUS - 2);
        let t = clamp_of(x - k as f64, 0.0, 1.0);
        let r = &self.e[j * MUS..];
        (T::from(1.0) - t) * r[k] + t * r[k + 1]
    }

    /// 2 ∫₀¹ E μ dμ of row j as interpolated: Gauss-Legendre on each piece between grid
    /// points, where the interpolant is smooth (exact to round-off).
    fn row_average(&self, j: usize) -> f64 {
        if j == 0 {
            return 1.0;
        }
        let nodes = gauss_legendre(16);
        let alpha = alpha_at(j);
        let mut s = 0.0;
        for k in 0..MUS - 1 {
            let (a, b) = (mu_of(alpha, v_at(k)), mu_of(alpha, v_at(k + 1)));
            for &(x, w) in &nodes {
                let mu = a + (b - a) * x;
                s += (b - a) * w * self.row(j, mu) * mu;
            }
        }
        2.0 * s
    }

    /// E(μ, α), interpolated.
    pub fn e(&self, alpha: f64, mu: f64) -> f64 {
        self.e_of(alpha, mu)
    }

    /// E_avg(α) = 2 ∫₀¹ E(μ, α) μ dμ of the interpolated table.
    pub fn e_avg(&self, alpha: f64) -> f64 {
        self.e_avg_of(alpha)
    }

    /// [`AlbedoTable::e`] over any number type: the exact derivative of the interpolant
    /// (bilinear in (√α, v)), piecewise smooth; on a cell edge it is the derivative of the
    /// cell above (t = 0 there), and 0 in α beyond the last row (α > 1).
    pub fn e_of<T: Real>(&self, alpha: T, mu: T) -> T {
        let (j, t) = alpha_position(alpha);
        self.row(j, mu) * (T::from(1.0) - t) + self.row(j + 1, mu) * t
    }

    /// [`AlbedoTable::e_avg`] over any number type (as [`AlbedoTable::e_of`]).
    pub fn e_avg_of<T: Real>(&self, alpha: T) -> T {
        let (j, t) = alpha_position(alpha);
        (T::from(1.0) - t) * self.e_avg[j] + t * self.e_avg[j + 1]
    }
}

impl<T: Real> DirectionalAlbedoOf<T> for AlbedoTable {
    fn e_of(&self, alpha: T, mu: T) -> T {
        AlbedoTable::e_of(self, alpha, mu)
    }
    fn e_avg_of(&self, alpha: T) -> T {
        AlbedoTable::e_avg_of(self, alpha)
    }
}

/// Gauss-Legendre nodes and weights on [0, 1] (Newton iteration on the Legendre
/// polynomial; deterministic, computed once).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            (0.5 * (1.0 - x), 0.5 * w)
        })
        .collect()
}

/// E(μ) of the lobe D G/(4 i.z o.z) (Fresnel 1) of an isotropic NDF of roughness `alpha`,
/// for the view at cosine μ, by the cubature of the module documentation (`nodes` per
/// dimension and segment).
pub fn directional_albedo<D: Ndf, G: MaskingShadowing>(
    ndf: &D,
    masking: &G,
    alpha: f64,
    mu: f64,
    nodes: &[(f64, f64)],
) -> f64 {
    let mu = mu.clamp(1e-9, 1.0);
    let s = safe_sqrt(1.0 - mu * mu);
    let o = DVec3::new(s, 0.0, mu);
    let theta_o = s.atan2(mu);
    // The half-vector polar angles below which i = o mirrored about m is above the horizon
    // for every azimuth (θ1), for some (up to θ2).
    let (t1, t2) = (0.5 * (FRAC_PI_2 - theta_o), 0.5 * (FRAC_PI_2 + theta_o));
    let tau_of = |t: f64| {
        let q = t.tan() / alpha;
        if q.is_finite() {
            q * q / (1.0 + q * q)
        } else {
            1.0
        }
    };
    // ∫ over φ ∈ (−φmax, φmax) of D G |o·m| / o.z at polar angle θ.
    let azimuths = |theta: f64, full: bool| {
        let (st, ct) = theta.sin_cos();
        let phi_max = if full {
            PI
        } else {
            (-mu * (2.0 * theta).cos() / (s * (2.0 * theta).sin()))
                .clamp(-1.0, 1.0)
                .acos()
        };
        let mut sum = 0.0;
        for &(x, w) in nodes {
            let (sp, cp) = (phi_max * x).sin_cos();
            let m = DVec3::new(st * cp, st * sp, ct);
            let i = reflect(o, m);
            if i.z > 0.0 {
                sum += w * ndf.d(m) * masking.g(ndf, i, o, m) * o.dot(m) / mu;
            }
        }
        2.0 * phi_max * sum
    };
    // τ = tan²θ/(α² + tan²θ) flattens the peak of D at θ = 0 (exactly so for GGX).
    // On a partial range the azimuth range has square-root ends (at θ1 and θ2, where it
    // opens and closes): the smoothstep map x ↦ 3x² − 2x³ removes them.
    let segment = |ta: f64, tb: f64, full: bool| {
        let mut sum = 0.0;
        for &(x, w) in nodes {
            let (y, w) = (x * x * (3.0 - 2.0 * x), w * 6.0 * x * (1.0 - x));
            let tau = ta + (tb - ta) * y;
            let theta = (alpha * (tau / (1.0 - tau)).sqrt()).atan();
            let dtheta =
                alpha / (2.0 * (tau * (1.0 - tau)).sqrt() * ((1.0 - tau) + alpha * alpha * tau));
            let v = azimuths(theta, full) * theta.sin() * dtheta;
            if v.is_finite() {
                sum += w * v;
            }
        }
        (tb - ta) * sum
    };
    // The azimuth range closes from π to π/2 over polar angles of the order of μ above θ1:
    // at grazing views that is far finer than the lobe, so the partial range is split
    // geometrically towards θ1.
    let mut total = segment(0.0, tau_of(t1), true);
    let mut hi = t2;
    while hi > t1 {
        let lo = if hi - t1 > mu {
            t1 + 0.25 * (hi - t1)
        } else {
            t1
        };
        total += segment(tau_of(lo), tau_of(hi), false);
        hi = lo;
    }
    total
}

/// The table of the family of `ndf` (see [`Distribution::roughness_of`]) with `masking`, built on first
/// use; `None` when the NDF is not of a one-parameter family.
pub fn table<D: Ndf + 'static, G: MaskingShadowing + 'static>(
    ndf: &D,
    masking: &G,
) -> Option<&'static AlbedoTable> {
    ndf.roughness_of()?;
    let family = ndf.clone();
    let masking = masking.clone();
    Some(cached(TypeId::of::<(D, G)>(), move || {
        let nodes = gauss_legendre(NODES);
        AlbedoTable::build(|alpha, mu| match family.with_roughness(alpha) {
            Some(d) => directional_albedo(&d, &masking, alpha, mu, &nodes),
            None => 1.0,
        })
    }))
}

/// A fresh (not cached) table of GGX with uncorrelated masking, for the `albedo table`
/// benchmark (benches/albedo_table.rs).
#[doc(hidden)]
pub fn build_uncached_ggx_table() -> AlbedoTable {
    use crate::models::masking::uncorrelated::Uncorrelated;
    use crate::models::ndf::ggx::Ggx;
    let nodes = gauss_legendre(NODES);
    AlbedoTable::build(|alpha, mu| {
        directional_albedo(&Ggx::isotropic(alpha), &Uncorrelated, alpha, mu, &nodes)
    })
}

/// The table of `key`, built by `build` the first time it is asked for. Different families
/// build in parallel; callers of one family wait for its one build.
fn cached(key: TypeId, build: impl FnOnce() -> AlbedoTable) -> &'static AlbedoTable {
    type Slots = Mutex<HashMap<TypeId, &'static OnceLock<AlbedoTable>>>;
    static SLOTS: OnceLock<Slots> = OnceLock::new();
    let slot = {
        let mut map = SLOTS
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        *map.entry(key)
            .or_insert_with(|| Box::leak(Box::new(OnceLock::new())))
    };
    slot.get_or_init(build)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::masking::heightcorrelated::HeightCorrelated;
    use crate::models::masking::uncorrelated::Uncorrelated;
    use crate::models::ndf::beckmann::Beckmann;
    use crate::models::ndf::ggx::Ggx;

    #[test]
    fn the_interpolant_has_exact_derivatives_and_f64_values() {
        use crate::math::dual::Dual;
        let t = table(&Ggx::isotropic(0.5), &Uncorrelated).unwrap();
        let rich = |f: &dyn Fn(f64) -> f64, x: f64| {
            let c = |h: f64| (f(x + h) - f(x - h)) / (2.0 * h);
            (4.0 * c(5e-7) - c(1e-6)) / 3.0
        };
        // Inside cells (α between rows, μ between columns), where the interpolant is smooth.
        for (alpha, mu) in [(0.3, 0.47), (0.07, 0.83), (0.79, 0.15)] {
            let (a, m) = (Dual::<2>::variable(alpha, 0), Dual::<2>::variable(mu, 1));
            let e = t.e_of(a, m);
            assert_eq!(e.v.to_bits(), t.e(alpha, mu).to_bits());
            let de_da = rich(&|x| t.e(x, mu), alpha);
            let de_dmu = rich(&|x| t.e(alpha, x), mu);
            assert!(
                (e.d[0] - de_da).abs() < 1e-6 * de_da.abs().max(1e-3),
                "{alpha} {mu}"
            );
            assert!(
                (e.d[1] - de_dmu).abs() < 1e-6 * de_dmu.abs().max(1e-3),
                "{alpha} {mu}"
            );
            let avg = t.e_avg_of(a);
            assert_eq!(avg.v.to_bits(), t.e_avg(alpha).to_bits());
            let want = rich(&|x| t.e_avg(x), alpha);
            assert!(
                (avg.d[0] - want).abs() < 1e-6 * want.abs().max(1e-3),
                "{alpha}"
            );
        }
        // On a row (α = (10/40)²) the derivative is the one of the cell above; beyond the last
        // row it is 0.
        let row = 0.0625;
        let above = (t.e(row + 1e-7, 0.5) - t.e(row, 0.5)) / 1e-7;
        let d = t.e_of(Dual::<1>::variable(row, 0), Dual::constant(0.5)).d[0];
        assert!(
            (d - above).abs() < 1e-4 * above.abs().max(1e-3),
            "{d} vs {above}"
        );
        assert_eq!(
            t.e_of(Dual::<1>::variable(1.2, 0), Dual::constant(0.5)).d[0],
            0.0
        );
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let r = gauss_legendre(8);
        assert!((r.iter().map(|p| p.1).sum::<f64>() - 1.0).abs() < 1e-14);
        // ∫₀¹ x^15 dx = 1/16 (degree 2n − 1)
        let s: f64 = r.iter().map(|(x, w)| w * x.powi(15)).sum();
        assert!((s - 1.0 / 16.0).abs() < 1e-14, "{s}");
    }

    /// E by a fine midpoint rule over the hemisphere of wi (the definition).
    fn albedo_by_definition<D: Ndf, G: MaskingShadowing>(ndf: &D, g: &G, mu: f64) -> f64 {
        let o = DVec3::new(safe_sqrt(1.0 - mu * mu), 0.0, mu);
        crate::testing::integrate(
            |i| {
                let h = halfway(i, o);
                if h.z <= 0.0 {
                    return 0.0;
                }
                ndf.d(h) * g.g(ndf, i, o, h) / (4.0 * o.z)
            },
            PI / 2.0,
            2000,
            1000,
        )
    }

    #[test]
    fn the_cubature_is_the_directional_albedo() {
        let nodes = gauss_legendre(NODES);
        for alpha in [0.2, 0.5, 1.0] {
            for mu in [0.05, 0.3, 0.8, 1.0] {
                let g = Ggx::isotropic(alpha);
                let a = directional_albedo(&g, &Uncorrelated, alpha, mu, &nodes);
                let b = albedo_by_definition(&g, &Uncorrelated, mu);
                assert!((a - b).abs() < 2e-4, "GGX α {alpha} μ {mu}: {a} vs {b}");
                let k = Beckmann::isotropic(alpha);
                let a = directional_albedo(&k, &HeightCorrelated, alpha, mu, &nodes);
                let b = albedo_by_definition(&k, &HeightCorrelated, mu);
                assert!(
                    (a - b).abs() < 2e-4,
                    "Beckmann α {alpha} μ {mu}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn lookups_bound_the_albedo_from_above_within_two_thousandths() {
        // Between the grid points, at roughness from 0.05 to 1 and every view: the raised
        // rows overestimate E by at most 2·10⁻³ and (up to the cubature's 5·10⁻⁵) never
        // underestimate it.
        let t = table(&Ggx::isotropic(0.5), &Uncorrelated).unwrap();
        let nodes = gauss_legendre(NODES);
        let (mut over, mut under) = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
        for a in 0..40 {
            let alpha = 0.05 + 0.95 * (a as f64 + 0.37) / 40.0;
            for k in 0..40 {
                let mu = ((k as f64 + 0.61) / 40.0).powi(2);
                let e =
                    directional_albedo(&Ggx::isotropic(alpha), &Uncorrelated, alpha, mu, &nodes);
                let d = t.e(alpha, mu) - e;
                if d > over.0 {
                    over = (d, alpha, mu);
                }
                if -d > under.0 {
                    under = (-d, alpha, mu);
                }
            }
        }
        crate::console::note(format!(
            "lookup − E: worst over {over:?}, worst under {under:?} (ΔE, α, μ)"
        ));
        assert!(over.0 < 2e-3, "{over:?}");
        assert!(under.0 < 1e-4, "{under:?}");
    }

    #[test]
    fn the_average_is_the_integral_of_the_lookups() {
        let t = table(&Ggx::isotropic(0.5), &HeightCorrelated).unwrap();
        for alpha in [0.0, 0.13, 0.5, 0.97] {
            let n = 20000;
            let s: f64 = (0..n)
                .map(|k| {
                    let mu = (k as f64 + 0.5) / n as f64;
                    t.e(alpha, mu) * mu
                })
                .sum::<f64>()
                * 2.0
                / n as f64;
            assert!((s - t.e_avg(alpha)).abs() < 1e-6, "{alpha}: {s}");
        }
        // The mirror loses nothing; GGX at α = 1 loses a fifth or more on average.
        assert_eq!(t.e_avg(0.0), 1.0);
        assert!(t.e_avg(1.0) < 0.8, "{}", t.e_avg(1.0));
    }

    #[test]
    fn families_have_their_own_tables_and_others_none() {
        let a = table(&Ggx::isotropic(0.3), &Uncorrelated).unwrap();
        let b = table(&Ggx::isotropic(0.9), &Uncorrelated).unwrap();
        let c = table(&Ggx::isotropic(0.3), &HeightCorrelated).unwrap();
        assert!(std::ptr::eq(a, b));
        assert!(!std::ptr::eq(a, c));
        // height-correlated masking shadows less: more single scattering
        assert!(c.e(0.8, 0.3) > a.e(0.8, 0.3));
        assert!(table(&Beckmann::unnormalized(0.3), &Uncorrelated).is_none());
    }
}
