//! `bbm export`: its clap options, translated into [`ExportConfig`].

use crate::error::Result;
use crate::tools::export::rgl::RglResolution;
use crate::tools::export::{ExportConfig, ExportFormat};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Options of `bbm export`.
#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Examples:\n  bbm export 'GGX(roughness = 0.2)' -o ggx.bsdf\n  \
    bbm export 'CookTorrance()' -o ct.binary\n  \
    bbm export 'GGX(roughness = 0.2)' --format mitsuba -o ggx.xml\n  \
    bbm export 'He()' --format pbrt -o he.pbrt   (writes he.pbrt and the table he.bsdf)"
)]
pub struct ExportArgs {
    /// The BSDF: a model string, @FILE, or FILE.fit:MATERIAL
    #[arg(value_name = "BSDF")]
    pub bsdf: String,
    /// Output file
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// Output format [default: from the extension: .bsdf, .binary, .xml (mitsuba), .pbrt]
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub format: Option<FormatArg>,
    /// .bsdf: θ_i nodes (uniform over 0-89°)
    #[arg(long, default_value_t = RglResolution::default().theta_i, value_name = "N", help_heading = "Tabulation (.bsdf)")]
    pub theta_i: usize,
    /// .bsdf: φ_i nodes (1: isotropic) [default: 1, or 16 for a model with anisotropic parameters]
    #[arg(long, value_name = "N", help_heading = "Tabulation (.bsdf)")]
    pub phi_i: Option<usize>,
    /// .bsdf: side of the NDF and projected-area grids
    #[arg(long, default_value_t = RglResolution::default().ndf, value_name = "N", help_heading = "Tabulation (.bsdf)")]
    pub ndf_resolution: usize,
    /// .bsdf: side of the visible-normal warp's grid
    #[arg(long, default_value_t = RglResolution::default().vndf, value_name = "N", help_heading = "Tabulation (.bsdf)")]
    pub vndf_resolution: usize,
    /// .bsdf: side of the luminance and RGB grids
    #[arg(long, default_value_t = RglResolution::default().luminance, value_name = "N", help_heading = "Tabulation (.bsdf)")]
    pub luminance_resolution: usize,
}

/// `--format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    Bsdf,
    Binary,
    Mitsuba,
    Pbrt,
}

impl ExportArgs {
    /// The export run: the format (given or from the extension) and the resolutions checked.
    pub fn config(self) -> Result<ExportConfig> {
        let format = match self.format {
            Some(FormatArg::Bsdf) => ExportFormat::Bsdf,
            Some(FormatArg::Binary) => ExportFormat::Binary,
            Some(FormatArg::Mitsuba) => ExportFormat::Mitsuba,
            Some(FormatArg::Pbrt) => ExportFormat::Pbrt,
            None => ExportFormat::from_path(&self.output)?,
        };
        let resolution = RglResolution {
            theta_i: self.theta_i,
            phi_i: self.phi_i.unwrap_or(1),
            ndf: self.ndf_resolution,
            vndf: self.vndf_resolution,
            luminance: self.luminance_resolution,
        };
        resolution.validate()?;
        let config = ExportConfig {
            bsdf: self.bsdf,
            output: self.output,
            format,
            resolution,
            phi_i_given: self.phi_i.is_some(),
        };
        if config.table_path() == config.output
            && format != ExportFormat::Bsdf
            && format != ExportFormat::Binary
        {
            return Err(crate::error::Error::Usage(
                "a snippet's output must not end in .bsdf (its table goes there)".into(),
            ));
        }
        Ok(config)
    }
}
