//! Joint design of a Wavefront Coded phase mask and its decoding filters for the iris recognition task (paper
//! Sec. 5): a parameterised mask family ([`config::MaskFamily`]), a merit function evaluated from the OTF through
//! focus, the decoding filters, the corneal reflection's spill into the iris ([`spill`]) and the fabrication limits
//! ([`merit::Problem`]), a derivative-free optimiser
//! ([`optimize::minimize`]), a check of each optimiser run on the task itself — the simulated iris score against
//! distance — and Monte Carlo tolerancing ([`tolerance`]).
//!
//! A [`DesignConfig`] (the shipped `default-design.toml`, or a user's file) sets up a [`Problem`]; [`design`] runs
//! the optimiser over it and the [`Task`] check, and returns an [`Outcome`] with the designed camera file.
//!
//! ```
//! use wfiris_design::{DesignConfig, Problem};
//! let problem = Problem::new(&DesignConfig::default()).unwrap();
//! // The default start is the plain 10-wave cubic; a stronger cubic keeps more modulation at the range's ends but
//! // pays in sag: the merit weighs both.
//! let start = problem.evaluate(&DesignConfig::default().mask.start_waves);
//! assert!(start.terms.min_mtf > 0.0 && start.terms.pv_sag_um < 40.0);
//! let none = problem.evaluate(&vec![0.0; DesignConfig::default().mask.terms.len()]);
//! assert!(none.terms.min_mtf < start.terms.min_mtf, "a plain lens loses the code band out of focus");
//! ```

pub mod config;
pub mod error;
pub mod merit;
pub mod optimize;
pub mod otf;
pub mod progress;
pub mod quadrature;
pub mod run;
pub mod spill;
pub mod task;
pub mod tolerance;

pub use config::DesignConfig;
pub use error::DesignError;
pub use merit::{Evaluation, Problem, Terms};
pub use progress::Progress;
pub use run::{design, Candidate, Outcome};
pub use task::{Task, TaskSummary};
