//! `bbm explore`'s options.

use crate::error::Result;
use crate::tools::explore::ExploreConfig;
use clap::Args;

/// Options of `bbm explore`.
#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Prints the page's URL (with its access token) and opens it in the \
    browser; Ctrl-C stops the server.\n\nExamples:\n  bbm explore 'GGX(roughness = 0.2)'\n  \
    bbm explore --no-browser --port 8123 --envmap studio.hdr 'Merl(gold.binary)' 'GGX()'"
)]
pub struct ExploreArgs {
    /// BSDFs to start with (model strings, @FILE or FILE.fit:MATERIAL); the first is
    /// edited, the others overlaid. Only these may read files (a MERL measurement, say)
    #[arg(value_name = "BSDF")]
    pub bsdfs: Vec<String>,
    /// Port on 127.0.0.1 (0: a free one)
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub port: u16,
    /// Do not open the page in a browser
    #[arg(long)]
    pub no_browser: bool,
    /// An environment map (.exr or .hdr latitude-longitude file) besides the built-in ones;
    /// may be given more than once
    #[arg(long, value_name = "FILE")]
    pub envmap: Vec<String>,
}

impl ExploreArgs {
    /// The explorer's run: the maps' arguments resolved.
    pub fn config(self) -> Result<ExploreConfig> {
        let envmaps = self
            .envmap
            .iter()
            .map(|a| crate::envmap::load::EnvSource::parse(a))
            .collect::<Result<Vec<_>>>()?;
        Ok(ExploreConfig {
            bsdfs: self.bsdfs,
            envmaps,
            port: self.port,
            open_browser: !self.no_browser,
        })
    }
}
