//! `bbm report`: the clap arguments, translated into a [`ReportConfig`].

use crate::error::Result;
use crate::tools::report::ReportConfig;
use std::path::PathBuf;

/// Options of `bbm report`.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Examples:\n  bbm report ngan_cooktorrance:alum-bronze ngan_ward:alum-bronze -o bronze\n  \
    bbm report 'GGX(roughness = 0.1)' 'GGX(roughness = 0.4)' -o roughness --json"
)]
pub struct ReportArgs {
    /// The BSDFs: model strings, @FILE, or FILE.fit:MATERIAL (at most 12)
    #[arg(value_name = "BSDF", required = true, num_args = 1..)]
    pub bsdfs: Vec<String>,
    /// The report's directory (made, or an earlier report there replaced)
    #[arg(short = 'o', long = "output", alias = "filename", value_name = "DIR")]
    pub output: PathBuf,
    /// Samples per pixel of the lat-long plots
    #[arg(long, default_value_t = 16, value_name = "N")]
    pub samples: u64,
    /// Width of the lat-long plots in pixels (their height is half of it)
    #[arg(long = "plot-width", default_value_t = 256, value_name = "N")]
    pub plot_width: usize,
    /// Width and height of the sphere renders in pixels
    #[arg(long = "render-size", default_value_t = 192, value_name = "N")]
    pub render_size: usize,
    /// Also write the figures as data to DIR/report.json
    #[arg(long)]
    pub json: bool,
}

impl ReportArgs {
    /// The report run, checked.
    pub fn config(self) -> Result<ReportConfig> {
        let c = ReportConfig {
            bsdfs: self.bsdfs,
            output: self.output,
            samples: self.samples,
            plot_width: self.plot_width,
            render_size: self.render_size,
            json: self.json,
        };
        c.validate()?;
        Ok(c)
    }
}
