//! BBM's tools (render-sphere, plot, check) and bbm's own (eval, list), as library code that
//! the CLI calls.

pub mod check;
pub mod list;
pub mod scratch;

use crate::importer::{BsdfImporter, Imported};

/// What every tool needs besides its own options: how to read BSDFs and how chatty to be.
#[derive(Clone, Copy)]
pub struct Context {
    pub importer: &'static dyn BsdfImporter,
    /// No progress bars.
    pub quiet: bool,
    /// Base seed of all random streams.
    pub seed: u64,
}

impl Context {
    /// Load a BSDF argument (`STRING`, `@FILE` or `FILE.fit:MATERIAL`), printing its warnings to
    /// stderr unless quiet.
    pub fn load_bsdf(&self, arg: &str) -> crate::error::Result<Imported> {
        let imported = crate::bsdf_arg::load_bsdf(arg, self.importer)?;
        for w in &imported.warnings {
            crate::console::note_text(&w.to_string());
        }
        Ok(imported)
    }
}
pub mod eval;
pub mod explore;
pub mod export;
pub mod fit;
pub mod plot;
pub mod progress;
pub mod render;
pub mod render_env;
pub mod report;
pub mod wasted;
pub mod watch;
