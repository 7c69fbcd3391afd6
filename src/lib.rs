//! bbm: analytic BSDF models, and the tools to render, plot and check them.
//!
//! The engine lives in `src/` (math, the [`bsdf::Bsdf`] trait, parameters, the registry,
//! importers, image I/O, the tools and the CLI); the models and their building blocks live in
//! `models/`, each model registering itself with `inventory::submit!`.

// Printing goes through `console` (clippy.toml says why).
#![deny(clippy::disallowed_macros)]

pub mod bsdf;
pub mod bsdf_arg;
pub mod generic;
pub mod grad;
pub mod importer;
pub mod math;
pub mod params;
pub mod prelude;
pub mod query;
pub mod registry;
pub mod spectrum;
pub mod stream;
pub mod tensor_file;

#[path = "../models/mod.rs"]
pub mod models;

pub use bsdf::{Bsdf, BsdfSample, Component, TransportMode};
pub use importer::parse_bsdf;
pub use registry::Registry;
pub use spectrum::Spectrum;
pub mod cli;
pub mod console;
pub mod envmap;
pub mod error;
pub mod files;
pub mod fits;
pub mod format;
pub mod image;
pub mod limits;
/// Test support shared by the unit tests (in `src/` and `models/`) and the integration tests
/// (`tests/*.rs`, through the crate's dev-dependency on itself with the `test-support`
/// feature): directions, parameter sets, planted defects and numerical checks.
#[cfg(any(test, feature = "test-support"))]
pub mod testing;
pub mod text;
pub mod tools;
