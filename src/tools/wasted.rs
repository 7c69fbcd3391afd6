//! Wasted samples: the fraction of a BSDF sampler's draws that give no direction or a
//! direction below the horizon, for a view θ from the normal. A renderer pays for such a draw
//! and gets nothing back, so it is a cost users compare between models (a half-vector sampler
//! that reflects the view about a drawn normal loses the normals that send it below the
//! surface; a visible-normal sampler loses fewer).
//!
//! The draws are the model's own `sample_batch` for component All, radiance, from seeded
//! streams per fixed chunk of draws (the figure does not depend on the thread count). For a
//! model that transmits (a BTDF), a direction below the surface is a refracted sample, not a
//! waste: only draws with no direction, a zero density or a non-finite direction count.

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::math::spherical;
use crate::stream::WASTED_UNIT_DRAWS;
use rayon::prelude::*;

/// The views of the validation report, in degrees from the normal.
pub const VIEWS_DEG: [f64; 2] = [10.0, 60.0];

/// Stream purpose of the draws (apart from the plot's purposes).
const PURPOSE: u64 = 0x5741_5354_4544;

/// The outcome of `draws` samples at one view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waste {
    /// The view, degrees from the normal (φ = 0).
    pub view_deg: f64,
    pub draws: u64,
    /// Draws that returned no sample.
    pub none: u64,
    /// Draws whose direction lies on or below the horizon (z ≤ 0, or not finite); for a model
    /// that transmits, draws with a zero density or a non-finite direction.
    pub below: u64,
}

impl Waste {
    /// (none + below)/draws; 0 for no draws.
    pub fn fraction(&self) -> f64 {
        if self.draws == 0 {
            0.0
        } else {
            (self.none + self.below) as f64 / self.draws as f64
        }
    }
}

/// Draw `draws` samples of `b` at the view `view_deg` from the normal and count the waste.
pub fn wasted(b: &dyn Bsdf, view_deg: f64, draws: usize, seed: u64) -> Waste {
    let wo = spherical::from_angles(0.0, view_deg.to_radians());
    let chunks = draws.div_ceil(WASTED_UNIT_DRAWS);
    let purpose = PURPOSE ^ view_deg.to_bits();
    let transmits = crate::registry::declared_transmission(b);
    let lost = |s: &crate::bsdf::BsdfSample| {
        let d = s.direction;
        if transmits {
            !d.is_finite() || s.pdf.is_nan() || s.pdf <= 0.0
        } else {
            d.z.is_nan() || d.z <= 0.0
        }
    };
    let (none, below) = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let n = WASTED_UNIT_DRAWS.min(draws - c * WASTED_UNIT_DRAWS);
            let mut rng = crate::stream::for_plot(seed, purpose, c as u64);
            let u: Vec<[f64; 2]> = (0..n)
                .map(|_| crate::stream::uniform_pair(&mut rng))
                .collect();
            let mut out = vec![None; n];
            b.sample_batch(
                &vec![wo; n],
                &u,
                Component::ALL,
                TransportMode::Radiance,
                &mut out,
            );
            out.iter().fold((0u64, 0u64), |(none, below), s| match s {
                None => (none + 1, below),
                Some(s) if lost(s) => (none, below + 1),
                Some(_) => (none, below),
            })
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    Waste {
        view_deg,
        draws: draws as u64,
        none,
        below,
    }
}

/// The waste at every view of [`VIEWS_DEG`].
pub fn wasted_at_views(b: &dyn Bsdf, draws: usize, seed: u64) -> Vec<Waste> {
    VIEWS_DEG
        .iter()
        .map(|&v| wasted(b, v, draws, seed))
        .collect()
}

/// A Markdown section: one row per (model, parameter label) with the wasted fraction at each
/// view.
pub fn markdown<'a>(rows: impl Iterator<Item = (&'a str, &'a str, &'a [Waste])>) -> String {
    let rows: Vec<_> = rows.filter(|r| !r.2.is_empty()).collect();
    let Some(first) = rows.first() else {
        return String::new();
    };
    let mut s = String::from(
        "\n## Wasted samples\n\nThe fraction of the sampler's draws that give no direction or one \
         below the horizon (component All; for a model that transmits, no direction or a zero \
         density, since its draws below the surface are refractions), at views θ from the \
         normal: effort a renderer \
         spends for nothing.\n\n| model | parameters |",
    );
    for w in first.2 {
        s.push_str(&format!(" θ = {}° |", w.view_deg));
    }
    s.push_str("\n|---|---|");
    for _ in first.2 {
        s.push_str("---|");
    }
    s.push('\n');
    for (model, label, w) in rows {
        s.push_str(&format!("| {model} | {label} |"));
        for x in w {
            s.push_str(&format!(" {:.1} % |", 100.0 * x.fraction()));
        }
        s.push('\n');
    }
    s
}

/// The waste as JSON values.
pub fn json(w: &[Waste]) -> serde_json::Value {
    serde_json::Value::Array(
        w.iter()
            .map(|x| {
                serde_json::json!({
                    "view_deg": x.view_deg, "draws": x.draws, "none": x.none,
                    "below_horizon": x.below, "fraction": x.fraction(),
                })
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tools::check::defects::{Broken, Defect};

    fn model(s: &str) -> Box<dyn Bsdf> {
        crate::parse_bsdf(s).unwrap()
    }

    #[test]
    fn cosine_sampling_wastes_nothing_and_a_planted_loss_is_counted() {
        let l = model("Lambertian()");
        for v in VIEWS_DEG {
            assert_eq!(wasted(l.as_ref(), v, 50_000, 1).fraction(), 0.0);
        }
        // 2 % of the draws sent below the horizon: counted as 2 % (binomial noise ~0.06 %).
        let broken = Broken::new(model("Lambertian()"), Defect::BelowHorizon(0.02));
        let w = wasted(&broken, 10.0, 50_000, 1);
        assert!((w.fraction() - 0.02).abs() < 0.003, "{w:?}");
        assert_eq!(w.none, 0);
    }

    #[test]
    fn half_vector_sampling_loses_the_normals_that_reflect_below_the_horizon() {
        // GGX(roughness = 0.5) samples all normals (not visible ones): at 60° about 1 in 6
        // reflected directions lies below the surface, the value the sample plots show.
        let g = model("GGX(roughness = 0.5)");
        let w = wasted_at_views(g.as_ref(), 100_000, 1);
        assert!(
            w.iter().all(|w| w.fraction() > 0.1 && w.fraction() < 0.3),
            "{w:?}"
        );
    }

    #[test]
    fn a_dielectrics_refracted_draws_are_not_waste() {
        // About 90 % of WalterDielectric's draws refract below the surface: samples, not waste.
        let d = model("WalterDielectric(roughness = 0.3)");
        for w in wasted_at_views(d.as_ref(), 50_000, 1) {
            assert!(w.fraction() < 0.05, "{w:?}");
        }
        // A reflection-only model's draws below the surface are waste.
        let broken = Broken::new(model("GGX(roughness = 0.3)"), Defect::BelowHorizon(0.5));
        assert!(wasted(&broken, 10.0, 50_000, 1).fraction() > 0.45);
    }

    #[test]
    fn the_figure_is_reproducible_and_depends_on_the_seed_only() {
        let g = model("GGX(roughness = 0.5)");
        let a = wasted(g.as_ref(), 60.0, 20_000, 7);
        let b = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| wasted(g.as_ref(), 60.0, 20_000, 7));
        assert_eq!(a, b);
        assert_ne!(a, wasted(g.as_ref(), 60.0, 20_000, 8));
        assert_eq!(wasted(g.as_ref(), 60.0, 0, 7).fraction(), 0.0);
    }

    #[test]
    fn markdown_lists_every_row_at_every_view() {
        let w = [
            Waste {
                view_deg: 10.0,
                draws: 10,
                none: 1,
                below: 1,
            },
            Waste {
                view_deg: 60.0,
                draws: 10,
                none: 0,
                below: 5,
            },
        ];
        let s = markdown([("GGX", "rough", &w[..])].into_iter());
        assert!(
            s.contains("| model | parameters | θ = 10° | θ = 60° |"),
            "{s}"
        );
        assert!(s.contains("| GGX | rough | 20.0 % | 50.0 % |"), "{s}");
        assert_eq!(markdown(std::iter::empty()), "");
    }
}
