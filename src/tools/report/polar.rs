//! In-plane polar plots (BRDF Explorer's polar plot): a light at incidence θ_i in the plane
//! φ = 180°, the view swept through the plane of incidence from θ_o = −90° (the light's side)
//! to +90°, the radius eval(in, out)·cos θ_i: the radiance reflected toward the view per unit
//! irradiance from the light (mean of RGB). Every BSDF of a report is drawn on the same axes.

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::math::DVec3;

/// The incidence angles (degrees) of the polar plots.
pub const INCIDENCE_DEG: [f64; 4] = [0.0, 30.0, 60.0, 80.0];

/// Views per curve: θ_o from −90° to 90° in steps of 1/8°.
pub const STEPS: usize = 1441;

/// One curve: eval·cos θ_i at each θ_o.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub theta_i_deg: f64,
    pub theta_o_deg: Vec<f64>,
    pub value: Vec<f64>,
}

/// The light's direction at incidence θ_i (the φ = 180° side).
pub fn light(theta_i_deg: f64) -> DVec3 {
    let t = theta_i_deg.to_radians();
    DVec3::new(-t.sin(), 0.0, t.cos())
}

/// The view at signed θ_o in the plane of incidence (negative: the light's side).
pub fn view(theta_o_deg: f64) -> DVec3 {
    let t = theta_o_deg.to_radians();
    DVec3::new(t.sin(), 0.0, t.cos())
}

/// The curve for one incidence angle, in one batch.
pub fn curve(b: &dyn Bsdf, theta_i_deg: f64) -> Curve {
    let theta_o_deg: Vec<f64> = (0..STEPS)
        .map(|k| -90.0 + 180.0 * k as f64 / (STEPS - 1) as f64)
        .collect();
    let wo: Vec<DVec3> = theta_o_deg.iter().map(|&t| view(t)).collect();
    let wi = vec![light(theta_i_deg); STEPS];
    let mut f = vec![crate::Spectrum::ZERO; STEPS];
    b.eval_batch(&wi, &wo, Component::ALL, TransportMode::Radiance, &mut f);
    let cos_i = theta_i_deg.to_radians().cos();
    let value = f
        .iter()
        .map(|v| (v.0[0] + v.0[1] + v.0[2]) / 3.0 * cos_i)
        .collect();
    Curve {
        theta_i_deg,
        theta_o_deg,
        value,
    }
}

/// The largest finite value of the curves (the chart's radius).
pub fn peak<'a>(curves: impl Iterator<Item = &'a Curve>) -> f64 {
    curves
        .flat_map(|c| c.value.iter())
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
}

/// The chart of one incidence angle: quarter circles of the radius, rays every 30°, the
/// light's direction, and each BSDF's curve (x = r sin θ_o, y = r cos θ_o).
pub fn svg(theta_i_deg: f64, curves: &[(&str, &Curve)]) -> crate::error::Result<String> {
    use super::charts::{colour, text};
    use crate::image::annotate::drawing_error;
    use crate::image::colormap::short;
    use plotters::prelude::*;
    let r = peak(curves.iter().map(|c| c.1));
    let r = if r > 0.0 { r } else { 1.0 };
    let grey = RGBColor(180, 180, 180);
    super::charts::svg((420, 260), |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(10)
            .caption(format!("θi = {theta_i_deg}°: eval·cos θi"), text(13))
            .build_cartesian_2d(-1.12 * r..1.12 * r, -0.1 * r..1.1 * r)
            .map_err(drawing_error)?;
        let circle = |f: f64| {
            (0..=90).map(move |k| {
                let a = (-90.0 + 2.0 * k as f64).to_radians();
                (f * r * a.sin(), f * r * a.cos())
            })
        };
        for q in 1..=4 {
            let f = q as f64 / 4.0;
            chart
                .draw_series(LineSeries::new(circle(f), grey))
                .map_err(drawing_error)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    short(f * r),
                    (f * r * 0.03, f * r),
                    text(10),
                )))
                .map_err(drawing_error)?;
        }
        for deg in (-90..=90).step_by(30) {
            let a = (deg as f64).to_radians();
            chart
                .draw_series(LineSeries::new(
                    [(0.0, 0.0), (r * a.sin(), r * a.cos())],
                    grey,
                ))
                .map_err(drawing_error)?;
            let at = (1.06 * r * a.sin() - 0.05 * r, 1.05 * r * a.cos());
            chart
                .draw_series(std::iter::once(Text::new(format!("{deg}°"), at, text(10))))
                .map_err(drawing_error)?;
        }
        let l = light(theta_i_deg);
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, 0.0), (l.x * r, l.z * r)],
                5,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(drawing_error)?;
        for (k, (label, c)) in curves.iter().enumerate() {
            let col = colour(k);
            let pts: Vec<(f64, f64)> = c
                .theta_o_deg
                .iter()
                .zip(&c.value)
                .filter(|(_, v)| v.is_finite())
                .map(|(t, v)| {
                    let a = t.to_radians();
                    let v = v.min(1.1 * r);
                    (v * a.sin(), v * a.cos())
                })
                .collect();
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(drawing_error)?
                .label(label.to_string())
                .legend(super::charts::swatch(col.stroke_width(2), 18));
        }
        super::charts::legend(&mut chart, SeriesLabelPosition::UpperLeft, 10)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_glossy_lobe_peaks_at_the_mirror_angle() {
        let b = crate::parse_bsdf("GGX(roughness = 0.1)").unwrap();
        for ti in [30.0, 60.0] {
            let c = curve(b.as_ref(), ti);
            let k = (0..STEPS)
                .max_by(|&a, &b| c.value[a].total_cmp(&c.value[b]))
                .unwrap();
            // GGX's peak leans a little toward grazing (the Fresnel and masking terms).
            assert!(
                (c.theta_o_deg[k] - ti).abs() < 3.0,
                "θi {ti}: peak at {}",
                c.theta_o_deg[k]
            );
        }
        // Lambertian: a semicircle-like curve albedo/π · cos θi at every view.
        let l = crate::parse_bsdf("Lambertian(albedo = 0.6)").unwrap();
        let c = curve(l.as_ref(), 60.0);
        let want = 0.6 / std::f64::consts::PI * 0.5;
        assert!(c.value[100..1340].iter().all(|v| (v - want).abs() < 1e-12));
    }

    #[test]
    fn the_chart_holds_every_curve() {
        let a = curve(crate::parse_bsdf("GGX()").unwrap().as_ref(), 30.0);
        let b = curve(crate::parse_bsdf("Lambertian()").unwrap().as_ref(), 30.0);
        let s = svg(30.0, &[("ggx", &a), ("lambert", &b)]).unwrap();
        assert!(s.starts_with("<svg") && s.contains("ggx") && s.contains("lambert"));
        // 2 curves, 4 circles, 7 rays
        let lines = s.matches("<polyline").count();
        assert!(lines >= 2 + 4 + 7, "{lines}");
    }
}
