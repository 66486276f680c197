//! Criterion benchmarks of the SWIRL toolkit live in `benches/benches/`.
