//! The native material of a renderer for a bbm model, where one exists: a Mitsuba 3 XML
//! `<bsdf>` element or a pbrt-v4 `Material` statement.
//!
//! Exact equivalents (the renderer's eval is the model's, term by term):
//!
//! | bbm | Mitsuba 3 | pbrt-v4 |
//! |-----|-----------|---------|
//! | Lambertian(albedo) | `diffuse` (reflectance = albedo) | `diffuse` (reflectance = albedo) |
//! | GGX(albedo, α, η) | `roughconductor` ggx, alpha = α, eta = η, k = 0, specular_reflectance = albedo (separable Smith G, the conductor Fresnel with k = 0 is the dielectric one) | — (pbrt-v4's masking is height-correlated) |
//! | CookTorranceWalter(albedo, α, η) | `roughconductor` beckmann, the same mapping (Mitsuba's Beckmann G1 is Walter's rational fit, as the model's) | — (no Beckmann in pbrt-v4) |
//! | GGXHeitz(albedo = 1, (αx, αy), η) | — (Mitsuba's masking is separable) | `conductor`, uroughness = αx, vroughness = αy, remaproughness false, eta = η, k = 0 (height-correlated Smith) |
//! | WalterDielectric((αx, αy), η) | `roughdielectric` ggx, alpha_u = αx, alpha_v = αy, int_ior = η, ext_ior = 1 | approximate: `dielectric` (height-correlated masking instead of separable) |
//!
//! Approximate (said in the output): DisneyPrincipled → Mitsuba's `principled` (a later
//! revision of the model: its diffuse retro-reflection, sheen and clearcoat terms differ,
//! and it has no subsurface term). Every other model, and these where the mapping does not
//! hold (GGXHeitz with albedo ≠ 1 for pbrt), is tabulated in a `.bsdf` file loaded by the
//! renderer's `measured` material. A transmitting model has no tabulation: without a native
//! equivalent it is an error.

use crate::bsdf::Bsdf;
use crate::params::ParamValue;
use crate::registry::Registry;

/// The renderer of a native snippet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Renderer {
    Mitsuba,
    Pbrt,
}

/// How faithful a native material is.
#[derive(Clone, Debug, PartialEq)]
pub enum Native {
    /// The same BSDF.
    Exact(String),
    /// A material that differs as the notes say.
    Approximate(String, Vec<String>),
}

/// The model's parameter values by name.
fn param(model: &dyn Bsdf, name: &str) -> Option<ParamValue> {
    let reg = Registry::global().ok()?.get(model.name())?;
    reg.params
        .iter()
        .zip(model.param_values())
        .find(|(p, _)| p.name == name)
        .map(|(_, v)| v)
}

fn scalar(model: &dyn Bsdf, name: &str) -> Option<f64> {
    match param(model, name)? {
        ParamValue::Scalar(v) => Some(v),
        _ => None,
    }
}

fn rgb(model: &dyn Bsdf, name: &str) -> Option<[f64; 3]> {
    match param(model, name)? {
        ParamValue::Rgb(v) => Some(v),
        ParamValue::Scalar(v) => Some([v; 3]),
        _ => None,
    }
}

fn vec2(model: &dyn Bsdf, name: &str) -> Option<[f64; 2]> {
    match param(model, name)? {
        ParamValue::Vec2(v) => Some(v),
        ParamValue::Scalar(v) => Some([v; 2]),
        _ => None,
    }
}

/// A number as the snippets write it (shortest round-trip form).
fn num(x: f64) -> String {
    format!("{x}")
}

fn mitsuba_rgb(name: &str, v: [f64; 3]) -> String {
    format!(
        "    <rgb name=\"{name}\" value=\"{}, {}, {}\"/>\n",
        num(v[0]),
        num(v[1]),
        num(v[2])
    )
}

fn mitsuba_float(name: &str, v: f64) -> String {
    format!("    <float name=\"{name}\" value=\"{}\"/>\n", num(v))
}

fn mitsuba_conductor(model: &dyn Bsdf, distribution: &str) -> Option<String> {
    let (albedo, alpha, eta) = (
        rgb(model, "albedo")?,
        scalar(model, "roughness")?,
        scalar(model, "eta")?,
    );
    Some(format!(
        "<bsdf type=\"roughconductor\">\n    <string name=\"distribution\" value=\"{distribution}\"/>\n{}{}{}    <boolean name=\"sample_visible\" value=\"true\"/>\n{}</bsdf>\n",
        mitsuba_float("alpha", alpha),
        mitsuba_float("eta", eta),
        mitsuba_float("k", 0.0),
        mitsuba_rgb("specular_reflectance", albedo),
    ))
}

/// The Mitsuba 3 element for `model`, if it has one.
pub fn mitsuba(model: &dyn Bsdf) -> Option<Native> {
    match model.name() {
        "Lambertian" => Some(Native::Exact(format!(
            "<bsdf type=\"diffuse\">\n{}</bsdf>\n",
            mitsuba_rgb("reflectance", rgb(model, "albedo")?)
        ))),
        "GGX" => mitsuba_conductor(model, "ggx").map(Native::Exact),
        "CookTorranceWalter" => mitsuba_conductor(model, "beckmann").map(Native::Exact),
        "WalterDielectric" => {
            let (a, eta) = (vec2(model, "roughness")?, scalar(model, "eta")?);
            Some(Native::Exact(format!(
                "<bsdf type=\"roughdielectric\">\n    <string name=\"distribution\" value=\"ggx\"/>\n{}{}{}{}</bsdf>\n",
                mitsuba_float("alpha_u", a[0]),
                mitsuba_float("alpha_v", a[1]),
                mitsuba_float("int_ior", eta),
                mitsuba_float("ext_ior", 1.0),
            )))
        }
        "DisneyPrincipled" => mitsuba_principled(model),
        _ => None,
    }
}

fn mitsuba_principled(model: &dyn Bsdf) -> Option<Native> {
    let s = |n: &str| scalar(model, n);
    let mut body = mitsuba_rgb("base_color", rgb(model, "baseColor")?);
    let pairs = [
        ("metallic", "metallic"),
        ("roughness", "roughness"),
        ("anisotropic", "anisotropic"),
        ("specular", "specular"),
        ("spec_tint", "specularTint"),
        ("sheen", "sheen"),
        ("sheen_tint", "sheenTint"),
        ("clearcoat", "clearcoat"),
        ("clearcoat_gloss", "clearcoatGloss"),
    ];
    for (theirs, ours) in pairs {
        body += &mitsuba_float(theirs, s(ours)?);
    }
    let mut notes = vec![
        "Mitsuba's principled is Burley's 2015 revision: its diffuse retro-reflection, sheen \
         and clearcoat terms differ from the 2012 BRDF bbm implements"
            .to_string(),
    ];
    if s("subsurface")? != 0.0 {
        notes.push(format!(
            "subsurface = {} is dropped (Mitsuba's principled has no subsurface term)",
            num(s("subsurface")?)
        ));
    }
    Some(Native::Approximate(
        format!("<bsdf type=\"principled\">\n{body}</bsdf>\n"),
        notes,
    ))
}

fn pbrt_spectrum(v: f64) -> String {
    format!("[ 360 {0} 830 {0} ]", num(v))
}

/// The pbrt-v4 statement for `model`, if it has one.
pub fn pbrt(model: &dyn Bsdf) -> Option<Native> {
    match model.name() {
        "Lambertian" => {
            let a = rgb(model, "albedo")?;
            Some(Native::Exact(format!(
                "Material \"diffuse\" \"rgb reflectance\" [ {} {} {} ]\n",
                num(a[0]),
                num(a[1]),
                num(a[2])
            )))
        }
        "GGXHeitz" if rgb(model, "albedo")? == [1.0; 3] => {
            let (a, eta) = (vec2(model, "roughness")?, scalar(model, "eta")?);
            Some(Native::Exact(format!(
                "Material \"conductor\"\n    \"float uroughness\" {} \"float vroughness\" {}\n    \"bool remaproughness\" false\n    \"spectrum eta\" {} \"spectrum k\" {}\n",
                num(a[0]),
                num(a[1]),
                pbrt_spectrum(eta),
                pbrt_spectrum(0.0)
            )))
        }
        "WalterDielectric" => {
            let (a, eta) = (vec2(model, "roughness")?, scalar(model, "eta")?);
            Some(Native::Approximate(
                format!(
                    "Material \"dielectric\"\n    \"float uroughness\" {} \"float vroughness\" {}\n    \"bool remaproughness\" false\n    \"float eta\" {}\n",
                    num(a[0]),
                    num(a[1]),
                    num(eta)
                ),
                vec![
                    "pbrt-v4's rough dielectric uses the height-correlated Smith masking, \
                     WalterDielectric the separable one (values differ most at grazing angles)"
                        .into(),
                ],
            ))
        }
        _ => None,
    }
}

/// The header comment's lines and the body of a snippet.
pub fn comment(renderer: Renderer, lines: &[String]) -> String {
    let mut out = String::new();
    match renderer {
        Renderer::Mitsuba => {
            for l in lines {
                out += &format!("<!-- {} -->\n", l.replace("--", "- -"));
            }
        }
        Renderer::Pbrt => {
            for l in lines {
                out += &format!("# {}\n", l.replace('\n', " "));
            }
        }
    }
    out
}

/// The statement that loads a tabulated `.bsdf` file.
pub fn measured(renderer: Renderer, file: &str) -> String {
    match renderer {
        Renderer::Mitsuba => format!(
            "<bsdf type=\"measured\">\n    <string name=\"filename\" value=\"{}\"/>\n</bsdf>\n",
            xml_escape(file)
        ),
        Renderer::Pbrt => format!(
            "Material \"measured\" \"string filename\" \"{}\"\n",
            file.replace('\\', "\\\\").replace('"', "\\\"")
        ),
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_bsdf;

    fn m(s: &str) -> Box<dyn Bsdf> {
        parse_bsdf(s).unwrap()
    }

    #[test]
    fn exact_equivalents_carry_the_parameters() {
        let Some(Native::Exact(s)) =
            mitsuba(m("GGX(albedo = [0.9, 0.8, 0.7], roughness = 0.25, eta = 1.7)").as_ref())
        else {
            panic!()
        };
        assert!(
            s.contains("\"ggx\"") && s.contains("alpha\" value=\"0.25\""),
            "{s}"
        );
        assert!(
            s.contains("eta\" value=\"1.7\"") && s.contains("\"0.9, 0.8, 0.7\""),
            "{s}"
        );
        let Some(Native::Exact(s)) = mitsuba(m("CookTorranceWalter(roughness = 0.3)").as_ref())
        else {
            panic!()
        };
        assert!(s.contains("\"beckmann\""), "{s}");
        let Some(Native::Exact(s)) = pbrt(m("Lambertian(albedo = 0.25)").as_ref()) else {
            panic!()
        };
        assert_eq!(
            s,
            "Material \"diffuse\" \"rgb reflectance\" [ 0.25 0.25 0.25 ]\n"
        );
        let Some(Native::Exact(s)) =
            mitsuba(m("WalterDielectric(roughness = [0.1, 0.2], eta = 1.33)").as_ref())
        else {
            panic!()
        };
        assert!(s.contains("alpha_v\" value=\"0.2\"") && s.contains("int_ior\" value=\"1.33\""));
    }

    #[test]
    fn models_without_an_equivalent_get_none_and_approximations_say_so() {
        assert_eq!(mitsuba(m("CookTorrance()").as_ref()), None);
        assert_eq!(mitsuba(m("GGXHeitz()").as_ref()), None);
        assert_eq!(pbrt(m("GGX()").as_ref()), None);
        // GGXHeitz maps to pbrt's conductor only without an albedo factor.
        assert_eq!(pbrt(m("GGXHeitz(albedo = 0.5)").as_ref()), None);
        assert!(matches!(
            pbrt(m("GGXHeitz(albedo = 1)").as_ref()),
            Some(Native::Exact(_))
        ));
        let Some(Native::Approximate(_, notes)) =
            mitsuba(m("DisneyPrincipled(subsurface = 0.5)").as_ref())
        else {
            panic!()
        };
        assert!(notes.iter().any(|n| n.contains("subsurface")), "{notes:?}");
    }
}
