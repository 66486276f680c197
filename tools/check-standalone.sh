#!/usr/bin/env bash
# Checks that the crates and the binary work outside this repository:
#  1. a scratch crate in a temporary directory, depending on swirl-envs and
#     swirl-segment (and swirl-core, for the traits) by path, builds and runs
#     a GridWorld rollout and Phase I on GridWorld demonstrations;
#  2. `cargo install --path crates/swirl-cli --root R`, then, from an empty
#     directory, `R/bin/swirl experiment gridworld --quick --out X`.
# Both reuse this repository's target directory, so nothing is rebuilt twice.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT

mkdir -p "$scratch/app/src"
cat > "$scratch/app/Cargo.toml" <<TOML
[package]
name = "swirl-standalone-check"
version = "0.0.0"
edition = "2024"
publish = false

[dependencies]
swirl-core = { path = "$repo/crates/swirl-core" }
swirl-envs = { path = "$repo/crates/swirl-envs" }
swirl-segment = { path = "$repo/crates/swirl-segment" }

[workspace]

[profile.release]
debug = "line-tables-only"
TOML
cp "$repo/Cargo.lock" "$scratch/app/Cargo.lock"
cat > "$scratch/app/src/main.rs" <<'RS'
use swirl_core::{Segmenter, as_dyn};
use swirl_envs::DomainConfig;
use swirl_segment::{SegmentParams, TscSegmenter};

fn main() {
    let domain = DomainConfig::from_name("gridworld").expect("gridworld");
    let mut env = domain.build_env().expect("env");
    env.reset(Some(1));
    let (mut steps, mut ret) = (0, 0.0);
    loop {
        let o = env.step(steps % env.n_actions());
        steps += 1;
        ret += o.reward;
        if o.terminated || o.truncated {
            break;
        }
    }
    let demos = domain.demonstrate(3, 1).expect("demonstrations");
    let params = SegmentParams { merge_threshold: 3.0, ..SegmentParams::default() };
    let seg = TscSegmenter::new(params).expect("params").segment(&as_dyn(&demos)).expect("Phase I");
    assert!(steps > 0 && !seg.is_empty());
    println!("gridworld rollout: {steps} steps, return {ret}; Phase I: {} regions", seg.len());
}
RS
(cd "$scratch/app" && cargo run --release -q)

cargo install -q --path "$repo/crates/swirl-cli" --root "$scratch/R" --locked
mkdir "$scratch/empty"
(cd "$scratch/empty" && "$scratch/R/bin/swirl" experiment gridworld --quick --quiet --out X)
test -s "$scratch/empty/X/summary.json" && test -s "$scratch/empty/X/curves.csv"
echo "standalone checks passed"
