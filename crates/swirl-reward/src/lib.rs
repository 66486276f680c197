//! swirl-reward (in progress).
