//! swirl-policy (in progress).
