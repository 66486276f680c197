//! swirl-segment (in progress).
