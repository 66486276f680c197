//! swirl-segment: Phase I of SWIRL (in progress).
#![deny(missing_docs)]

pub mod dpgmm;
pub mod error;

pub use error::SegmentError;
