//! Every check on DisneyPrincipled with every lobe switched on (the model's own tests in
//! models/disneyprincipled.rs test its lobes; the checks are a tool, which models do not
//! import, so this test of the two together stands here).

use bbm::tools::check::{run_check, AllOptions};

/// Every lobe switched on, anisotropic, tinted (`FULL` of the model's tests).
const FULL: &str = "baseColor = [0.7, 0.3, 0.1], metallic = 0.3, subsurface = 0.6, \
    specular = 0.7, roughness = 0.4, specularTint = 0.5, anisotropic = 0.8, sheen = 1, \
    sheenTint = 0.5, clearcoat = 1, clearcoatGloss = 0.6";

#[test]
fn the_full_model_passes_every_check() {
    let b = bbm::parse_bsdf(&format!("DisneyPrincipled({FULL})")).unwrap();
    for check in [
        "sample",
        "pdfInt",
        "pdf",
        "reciprocity",
        "reflectance",
        "adjoint",
    ] {
        let r = run_check(check, b.as_ref(), &AllOptions::default()).unwrap();
        assert!(r.passed(), "{check}: {}", r.text());
    }
}
