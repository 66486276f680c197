# Recipes of the SWIRL toolkit. Each has a cargo alias (.cargo/config.toml)
# so the same command works without `just`.

# Run an experiment of the paper: `just experiment pp-po`
experiment NAME *ARGS:
    cargo run --release -q -p swirl-cli --bin swirl -- experiment {{NAME}} {{ARGS}}

# Phase I on demonstration files: `just segment fixtures/synthetic/lin-3x2 --out seg.json`
segment *ARGS:
    cargo run --release -q -p swirl-cli --bin swirl -- segment {{ARGS}}

# Any swirl subcommand: `just swirl env list`
swirl *ARGS:
    cargo run --release -q -p swirl-cli --bin swirl -- {{ARGS}}

# Phase I on the independent suite, through the binary (report only)
independent *ARGS:
    cargo build --release -q -p swirl-cli
    python3 tools/independent_suite.py {{ARGS}}

# The whole test suite (as CI runs it)
test:
    cargo test --release --workspace

# Criterion benchmarks
bench *ARGS:
    cargo bench -p swirl-benches {{ARGS}}
