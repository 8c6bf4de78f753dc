//! The figures of the `ptc` studies, built from the library's results.

mod assess;
mod obstacles;
mod study;

pub use assess::assess;
pub use obstacles::obstacles;
pub use study::study_fig2;
mod sweep;
pub use sweep::{heatmap, sweep};
