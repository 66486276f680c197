//! swirl-envs (in progress).
