//! `bbm fit`: fit a model's parameters to a reference (a MERL measurement, a fitted material,
//! another model) and write the result as a fit-file line (`name = BSDF`), usable as
//! `FILE.fit:MATERIAL` everywhere. See docs/fitting.md for the losses, their direction
//! sampling and the optimisers.
//!
//! One concept per file: [`space`] (free parameters, names, bounds, unbounded coordinates),
//! [`directions`] (direction pairs and their measure), [`loss`] (the losses and the evaluated
//! reference), [`scales`] (closed-form albedos), [`problem`] (the objective the optimisers
//! see), [`optimizer`] (Nelder-Mead, L-BFGS, BBM's compass search), [`driver`] (one fit from
//! several starts), [`batch`] (many fits in one run), [`fitfile`] (atomic fit-file writes).

pub mod batch;
pub mod directions;
pub mod driver;
pub mod fitfile;
pub mod loss;
pub mod optimizer;
pub mod problem;
pub mod scales;
pub mod space;

pub use batch::{run, FitConfig, FitJob};
pub use driver::{fit, target_for, DirectionChoice, FitReport, FitSettings};
pub use loss::LossKind;
pub use optimizer::OptimizerKind;
