//! The command line's names for the tools' choices: `clap::ValueEnum` for enums that the
//! tools define (plot kinds, colour maps, losses, optimisers, direction sets), written here so
//! that the tools do not depend on clap. Names and help texts are the ones `--help` prints.

use crate::image::colormap::ColorMap;
use crate::tools::fit::driver::DirectionChoice;
use crate::tools::fit::loss::LossKind;
use crate::tools::fit::optimizer::OptimizerKind;
use crate::tools::plot::PlotKind;
use clap::builder::PossibleValue;
use clap::ValueEnum;

/// `impl ValueEnum for T` from (variant, name, [aliases], help) rows, in `--help`'s order.
macro_rules! value_enum {
    ($t:ty { $($v:ident => $name:literal $([$($alias:literal),*])? : $help:literal,)* }) => {
        impl ValueEnum for $t {
            fn value_variants<'a>() -> &'a [Self] {
                &[$(<$t>::$v),*]
            }
            fn to_possible_value(&self) -> Option<PossibleValue> {
                Some(match self {
                    $(<$t>::$v => {
                        let p = PossibleValue::new($name)$($(.alias($alias))*)?;
                        if $help.is_empty() { p } else { p.help($help) }
                    })*
                })
            }
        }
    };
}

value_enum!(PlotKind {
    Eval => "eval": "eval(ω, view) · cos θ_ω",
    Pdf => "pdf": "pdf(ω, view) times the pixel's solid angle",
    Sample => "sample": "a histogram of sample(view, ξ)",
});

value_enum!(ColorMap {
    Viridis => "viridis": "",
    Magma => "magma": "",
    Inferno => "inferno": "",
    Plasma => "plasma": "",
    Cividis => "cividis": "",
    RdBu => "rdbu" ["diverging"]: "Diverging red-blue for signed values (differences)",
    TrueColour => "none": "True colour (RGB through the exposure, no colour bar)",
});

value_enum!(LossKind {
    L2 => "l2": "BBM's nganL2: cosine-weighted L2, weighted by sin θi sin θo",
    Log => "log": "BBM's standardLog: cosine-weighted log, weighted by sin θi sin θo",
    LowL2 => "low-l2": "BBM's lowL2: cosine-weighted L2, weighted by sin θi",
    LowLog => "low-log": "BBM's lowLog: cosine-weighted log, weighted by sin θi",
    BieronL2 => "bieron-l2": "BBM's bieronL2: cosine-weighted L2, weighted by cos θo sin θi sin θo",
    BieronLog => "bieron-log": "BBM's bieronLog: cosine-weighted log, weighted by cos θo sin θi sin θo",
    Ngan => "ngan": "Ngan et al. 2005: RMS of the cosine-weighted difference over the solid angle",
    E1 => "e1": "Löw et al. 2012's E1 (Ngan et al.'s metric)",
    E2 => "e2": "Löw et al. 2012's E2: RMS of the difference of ln(1 + f cos θi)",
});

value_enum!(OptimizerKind {
    Auto => "auto": "L-BFGS with exact gradients where every model of the tree has derivatives, else Nelder-Mead",
    NelderMead => "nelder-mead": "Nelder-Mead simplex (argmin), restarted from its best point until it stops improving",
    Lbfgs => "lbfgs": "L-BFGS with More-Thuente line search (argmin): exact gradients where the model has derivatives, else central differences",
    Compass => "compass": "BBM's compass (pattern) search, in the parameters' own units",
});

value_enum!(DirectionChoice {
    Auto => "auto": "BBM's grid for BBM's losses; MERL's grid for a Merl reference, else stratified",
    Bbm => "bbm": "BBM's spherical grid (--bbm-in, --bbm-out)",
    Merl => "merl": "MERL's half/difference-angle grid (--merl-stride)",
    Stratified => "stratified": "Jittered strata uniform in solid angle (--strata)",
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tool_enum_parses_its_names_and_the_tools_agree_on_them() {
        for k in LossKind::value_variants() {
            assert_eq!(LossKind::from_str(k.name(), false), Ok(*k));
        }
        for k in OptimizerKind::value_variants() {
            assert_eq!(OptimizerKind::from_str(k.name(), false), Ok(*k));
        }
        assert_eq!(ColorMap::from_str("diverging", false), Ok(ColorMap::RdBu));
        assert_eq!(PlotKind::from_str("sample", false), Ok(PlotKind::Sample));
        assert!(DirectionChoice::from_str("grid", false).is_err());
    }
}
