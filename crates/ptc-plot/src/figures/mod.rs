//! The figures of the `ptc` studies, built from the library's results.

mod assess;
mod obstacles;
mod study;

pub use assess::assess;
pub use obstacles::obstacles;
pub use study::{study_fig2, study_fig2_draws, study_fig2_of};
mod sweep;
pub use sweep::{heatmap, sweep};
