//! Reports: the study's tables as Markdown (and, with the plotting layer, HTML). A layer on top of
//! the numerical modules.

mod markdown;

pub use markdown::{study_markdown, study_table_text};
