#!/usr/bin/env bash
# Byte-identity check of Phase I (docs/SEGMENTATION.md, "Byte-identity check").
#
#   tools/golden_segment.sh record [DIR]   # at the commit before a change
#   tools/golden_segment.sh check  [DIR]   # after it: exits 1 on any difference
#
# DIR defaults to target/golden-segment. It writes, with the release build of
# the working tree:
#   - the segmentation JSON of every committed demonstration set
#     (fixtures/demos/*) at the default parameters,
#   - the segmentation JSON of every experiment file's demonstration set
#     (envs/*.ron) with that experiment's Phase I settings (`--preset`; the
#     Acrobot experiments' rollouts are the copy in fixtures/demos/acrobot),
#   - the segmentation JSON of every synthetic fixture (fixtures/synthetic/*),
#   - the per-case lines of `eval_synthetic` (F1, precision, recall, found
#     count, and for every imperfect case its transitions and diagnostics) on
#     the fixtures and on both halves of the four development suites, with the
#     wall-clock times cut out.
# `check` compares every file byte for byte. With GOLDEN_IGNORE_PARAMS=1 it
# first drops `diagnostics.params` (the echo of every parameter) from the
# JSON files, for changes that only remove parameters.
set -euo pipefail

mode=${1:-}
case "$mode" in
record | check) ;;
*)
    echo "usage: $0 record|check [DIR]" >&2
    exit 2
    ;;
esac
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
dir=${2:-target/golden-segment}
out="$dir/$mode"
rm -rf "$out"
mkdir -p "$out"

nice -n 15 cargo build --release -q -p swirl-cli --bin swirl
nice -n 15 cargo build --release -q -p swirl-segment --example eval_synthetic
swirl=target/release/swirl
eval=target/release/examples/eval_synthetic

seg() { # OUT ARGS...
    local o=$1
    shift
    nice -n 15 "$swirl" segment "$@" --out "$out/$o.json" >/dev/null
}

for d in fixtures/demos/*/; do
    seg "demos-$(basename "$d")" "$d"
done
for f in envs/*.ron; do
    name=$(basename "$f" .ron)
    d=$(sed -n 's/.*Fixture(dir: "\.\.\/\([^"]*\)").*/\1/p' "$f" | head -1)
    if [ -z "$d" ] && [ "${name#acrobot}" != "$name" ]; then
        d=fixtures/demos/acrobot
    fi
    if [ -z "$d" ]; then
        echo "golden: $f names no committed demonstration set; skipped" >&2
        continue
    fi
    seg "env-$name" "$d" --preset "$f"
done
for d in fixtures/synthetic/*/; do
    seg "synthetic-$(basename "$d")" "$d"
done
# Per-case lines; the times (` 0.123s`, and the summary rows' seconds) cut out.
strip_times() {
    sed -E -e 's/ [0-9]+\.[0-9]+s$//' \
        -e 's/^(\|[^|]*\|[^|]*\|[^|]*\|[^|]*\|[^|]*\|) [0-9]+\.[0-9]+ \|/\1 - |/' \
        -e 's/^(\|[^|]*\|[^|]*\|[^|]*\|[^|]*\|) [0-9]+\.[0-9]+ \|$/\1 - |/'
}
nice -n 15 "$eval" --fixtures --verbose | strip_times >"$out/eval-fixtures.txt"
for s in --suite --suite-b --noisy-suite --minjerk-suite; do
    nice -n 15 "$eval" "$s" --verbose default | strip_times >"$out/eval${s#-}.txt"
done

if [ "$mode" = check ]; then
    ref="$dir/record"
    if [ ! -d "$ref" ]; then
        echo "golden: no $ref; run '$0 record' at the commit before the change" >&2
        exit 2
    fi
    a="$ref" b="$out"
    if [ "${GOLDEN_IGNORE_PARAMS:-0}" = 1 ]; then
        a="$dir/record-noparams" b="$dir/check-noparams"
        for pair in "$ref:$a" "$out:$b"; do
            src=${pair%%:*} dst=${pair#*:}
            rm -rf "$dst"
            cp -r "$src" "$dst"
            python3 - "$dst" <<'EOF'
import json, pathlib, sys
for p in pathlib.Path(sys.argv[1]).glob("*.json"):
    v = json.loads(p.read_text())
    v.get("diagnostics", {}).pop("params", None)
    p.write_text(json.dumps(v, sort_keys=True, indent=1))
EOF
        done
    fi
    if diff -r -q "$a" "$b"; then
        echo "golden: $(ls "$b" | wc -l) outputs byte-identical"
    else
        echo "golden: outputs differ (diff -r $a $b)" >&2
        exit 1
    fi
fi
