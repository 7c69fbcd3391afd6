//! Directional albedo against the view angle: a(o) = ∫ f(i, o) |cos θ_i| di over the whole
//! sphere (reflection and transmission), by the check engine's deterministic adaptive
//! cubature with its error estimate, beside the model's `reflectance(o)` approximation.
//!
//! The sphere is parametrised about the mirror direction of the view (θ' = π s², φ'), so a
//! narrow specular peak sits at the pole of the parametrisation, where the points crowd,
//! rather than somewhere between the rule's points. The figure is the mean of the three
//! channels; the report's JSON has each channel's reflectance().

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::math::cubature::{integrate_2d, Tolerance};
use crate::math::frame::Frame;
use crate::math::{spherical, DVec3};
use rayon::prelude::*;
use std::f64::consts::PI;

/// The view angles (degrees from the normal) of the albedo curve.
pub const THETAS_DEG: [f64; 12] = [
    0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 75.0, 80.0, 85.0, 89.0,
];

/// The cubature's settings: a 16 x 16 start grid, then adaptive refinement.
pub const TOLERANCE: Tolerance = Tolerance {
    grid: 16,
    abs: 1e-6,
    rel: 1e-4,
    max_evals: 300_000,
};

/// One point of the curve.
#[derive(Clone, Debug, PartialEq)]
pub struct AlbedoPoint {
    pub theta_deg: f64,
    /// The cubature estimate (mean of RGB) and its error estimate.
    pub cubature: f64,
    pub error: f64,
    pub converged: bool,
    pub evals: usize,
    /// The model's reflectance(o), per channel.
    pub reflectance: [f64; 3],
}

impl AlbedoPoint {
    pub fn reflectance_mean(&self) -> f64 {
        self.reflectance.iter().sum::<f64>() / 3.0
    }
}

/// The view at `theta_deg` from the normal (φ = 0).
pub fn view(theta_deg: f64) -> DVec3 {
    spherical::from_angles(0.0, theta_deg.to_radians())
}

/// a(o) by cubature: (value, error estimate, converged, evaluations).
pub fn albedo(b: &dyn Bsdf, wo: DVec3) -> (f64, f64, bool, usize) {
    let mirror = DVec3::new(-wo.x, -wo.y, wo.z);
    let frame = Frame::from_normal(mirror);
    let f = |s: f64, phi: f64| {
        let theta = PI * s * s;
        let wi = frame.to_world(spherical::from_angles(phi, theta));
        let v = b.eval(wi, wo, Component::ALL, TransportMode::Radiance);
        let jacobian = theta.sin() * 2.0 * PI * s;
        (v.0[0] + v.0[1] + v.0[2]) / 3.0 * wi.z.abs() * jacobian
    };
    let e = integrate_2d(f, [0.0, 1.0], [0.0, 2.0 * PI], TOLERANCE);
    (e.value[0], e.error[0], e.converged, e.evals)
}

/// The curve at every angle of [`THETAS_DEG`] (the angles in parallel).
pub fn curve(b: &dyn Bsdf) -> Vec<AlbedoPoint> {
    let wo: Vec<DVec3> = THETAS_DEG.iter().map(|&t| view(t)).collect();
    let mut refl = vec![crate::Spectrum::ZERO; wo.len()];
    b.reflectance_batch(&wo, Component::ALL, TransportMode::Radiance, &mut refl);
    THETAS_DEG
        .par_iter()
        .zip(wo.par_iter())
        .zip(refl.par_iter())
        .map(|((&theta_deg, &o), r)| {
            let (cubature, error, converged, evals) = albedo(b, o);
            AlbedoPoint {
                theta_deg,
                cubature,
                error,
                converged,
                evals,
                reflectance: r.0,
            }
        })
        .collect()
}

/// The chart: every BSDF's cubature points with error bars (solid) and reflectance()
/// (dashed), in the BSDF's colour.
pub fn svg(curves: &[(&str, &[AlbedoPoint])]) -> crate::error::Result<String> {
    use super::charts::{colour, text};
    use crate::image::annotate::drawing_error;
    use plotters::prelude::*;
    let top = curves
        .iter()
        .flat_map(|(_, c)| c.iter())
        .flat_map(|p| [p.cubature + p.error, p.reflectance_mean()])
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let top = if top > 0.0 { top * 1.08 } else { 1.0 };
    super::charts::svg((560, 360), |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .caption("directional albedo", text(14))
            .build_cartesian_2d(0.0..90.0, 0.0..top)
            .map_err(drawing_error)?;
        chart
            .configure_mesh()
            .x_desc("view θ (degrees)")
            .y_desc("albedo")
            .label_style(text(11))
            .axis_desc_style(text(12))
            .draw()
            .map_err(drawing_error)?;
        for (k, (label, c)) in curves.iter().enumerate() {
            let col = colour(k);
            let pts: Vec<(f64, f64)> = c
                .iter()
                .filter(|p| p.cubature.is_finite())
                .map(|p| (p.theta_deg, p.cubature))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(drawing_error)?
                .label(format!("{label} (cubature)"))
                .legend(super::charts::swatch(col.stroke_width(2), 18));
            chart
                .draw_series(c.iter().filter(|p| p.cubature.is_finite()).map(|p| {
                    ErrorBar::new_vertical(
                        p.theta_deg,
                        p.cubature - p.error,
                        p.cubature,
                        p.cubature + p.error,
                        col.filled(),
                        6,
                    )
                }))
                .map_err(drawing_error)?;
            let refl: Vec<(f64, f64)> = c
                .iter()
                .map(|p| (p.theta_deg, p.reflectance_mean()))
                .filter(|p| p.1.is_finite())
                .collect();
            chart
                .draw_series(DashedLineSeries::new(refl, 6, 4, col.stroke_width(1)))
                .map_err(drawing_error)?
                .label(format!("{label} reflectance()"))
                .legend(super::charts::swatch(col.into(), 8));
        }
        super::charts::legend(&mut chart, SeriesLabelPosition::LowerLeft, 11)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambertian_albedo_is_its_albedo_at_every_angle() {
        let b = crate::parse_bsdf("Lambertian(albedo = [0.2, 0.5, 0.8])").unwrap();
        for p in curve(b.as_ref()) {
            // the truth within the error bar, the bar within the tolerance
            assert!((p.cubature - 0.5).abs() <= 2.0 * p.error + 1e-12, "{p:?}");
            assert!(p.error <= 0.5 * TOLERANCE.rel && p.converged, "{p:?}");
            assert!((p.reflectance_mean() - 0.5).abs() < 1e-12);
        }
    }

    #[test]
    fn a_sharp_lobe_is_integrated_and_a_planted_gain_is_seen() {
        // A near-mirror GGX: the peak is a fraction of a degree wide.
        let sharp = crate::parse_bsdf("GGX(roughness = 0.01, albedo = 1)").unwrap();
        let (a, err, _, _) = albedo(sharp.as_ref(), view(30.0));
        // Fresnel (eta 1.3) near normal incidence reflects about 2 %; the lobe is found.
        assert!(
            a > 0.01 && a < 0.1 && err < 0.01 * a.max(1e-3),
            "{a} ± {err}"
        );
        use crate::tools::check::defects::{Broken, Defect};
        let broken = Broken::new(
            crate::parse_bsdf("GGX(roughness = 0.01, albedo = 1)").unwrap(),
            Defect::EvalScale(1.5),
        );
        let (b, _, _, _) = albedo(&broken, view(30.0));
        assert!((b / a - 1.5).abs() < 0.01, "{a} {b}");
    }
}
