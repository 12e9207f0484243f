//! The verification and benchmark harness of meltsph.
//!
//! A [`case::Case`] builds a scene, runs it, compares it with `reference-data/<case>/` and
//! returns metric rows, a time series and plots; [`run::run_cases`] resolves parameters,
//! runs cases in a thread pool, applies the gates of `gates.json` and writes the reports
//! (see the contract in the workspace README).

pub mod analytic;
pub mod bench;
pub mod case;
pub mod cases;
pub mod checkpoint;
pub mod cli;
pub mod conservation;
pub mod consistency;
pub mod convergence;
pub mod material;
pub mod melt;
pub mod metrics;
pub mod output;
pub mod params;
pub mod plot;
pub mod progress;
pub mod random;
pub mod reference;
pub mod report;
pub mod run;
pub mod scenes;
pub mod shifted;
pub mod size;
pub mod slab;
pub mod vtk;
