//! Seed derivation.
//!
//! All randomness flows from one user seed. Independent streams (one per
//! demonstration, method, seed index, evaluation episode ...) are derived
//! with [`derive`](fn@derive), a SplitMix64-based mix of the parent seed and a tag, so
//! a stream depends only on *what* it is for, never on scheduling order.
//! Every RNG in the toolkit is [`Rng`] (`Xoshiro256PlusPlus`), whose output
//! stream is fixed by its specification.
use rand::SeedableRng;

/// The toolkit's RNG: fixed, documented stream, cheap to clone.
pub type Rng = rand::rngs::Xoshiro256PlusPlus;

/// SplitMix64 finaliser.
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Derive a child seed from a parent seed and a numeric tag.
#[inline]
pub fn derive(parent: u64, tag: u64) -> u64 {
    splitmix64(splitmix64(parent) ^ tag.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// Derive a child seed from a parent seed and a string tag (FNV-1a of the tag).
pub fn derive_str(parent: u64, tag: &str) -> u64 {
    derive(parent, fnv1a(tag))
}

/// FNV-1a (64-bit) hash of a string: stable across platforms and versions.
pub fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    h
}

/// A fresh RNG seeded from `seed`.
pub fn rng(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    #[test]
    fn derived_seeds_differ_and_repeat() {
        assert_eq!(derive(1, 2), derive(1, 2));
        assert_ne!(derive(1, 2), derive(1, 3));
        assert_ne!(derive(1, 2), derive(2, 2));
        assert_ne!(derive_str(7, "svm"), derive_str(7, "q"));
        // FNV-1a reference values.
        assert_eq!(fnv1a(""), 0xCBF2_9CE4_8422_2325);
        assert_eq!(fnv1a("a"), 0xAF63_DC4C_8601_EC8C);
        let a: f64 = rng(5).random();
        let b: f64 = rng(5).random();
        assert_eq!(a, b);
    }
}
