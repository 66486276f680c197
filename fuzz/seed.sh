#!/usr/bin/env bash
# Build the seed corpora of the fuzz targets from the repository's own files
# into fuzz/seeds/TARGET/ (not committed; `cargo fuzz cmin` reduces them
# into fuzz/corpus/TARGET/, which is). Needs a built `swirl` binary for the
# JSON/RON demonstrations, segmentations and reward files it generates:
# SWIRL=path/to/swirl (default: target/release/swirl of the repository).
# The first byte of a demo, segmentation or reward input picks its format
# (see each target's header).
set -euo pipefail
cd "$(dirname "$0")/.."
SWIRL=${SWIRL:-target/release/swirl}
out=fuzz/seeds
rm -rf "$out"
mkdir -p "$out"/{demo,segmentation,rewards,experiment,map}
gen=$(mktemp -d)
trap 'rm -rf "$gen"' EXIT

prefix() { # prefix BYTE SRC DEST
    { printf "\\x$1"; cat "$2"; } > "$3"
}

# Demonstrations: every committed CSV under 64 KB, and JSON/RON ones generated.
i=0
while IFS= read -r f; do
    prefix 00 "$f" "$out/demo/csv-$i"
    i=$((i + 1))
done < <(find fixtures -name '*.csv' -size -64k | sort)
for d in gridworld pp-fo cutting; do
    for fmt in json ron; do
        "$SWIRL" env demos "$d" -n 2 --seed 1 --format "$fmt" --out "$gen/$d-$fmt" > /dev/null
        b=01; [ "$fmt" = ron ] && b=02
        for f in "$gen/$d-$fmt"/*; do prefix "$b" "$f" "$out/demo/$d-$fmt-$(basename "$f")"; done
    done
done

# Segmentations and reward files of committed demonstrations.
for d in gridworld two-bridges pp-fo; do
    for fmt in json ron; do
        b=00; [ "$fmt" = ron ] && b=01
        "$SWIRL" segment "fixtures/demos/$d" --preset "$d" --out "$gen/seg-$d.$fmt" > /dev/null
        prefix "$b" "$gen/seg-$d.$fmt" "$out/segmentation/$d.$fmt"
        "$SWIRL" reward --demos "fixtures/demos/$d" --segmentation "$gen/seg-$d.$fmt" \
            --out "$gen/rq-$d.$fmt" > /dev/null
        prefix "$b" "$gen/rq-$d.$fmt" "$out/rewards/quadratic-$d.$fmt"
    done
done
for fmt in json ron; do
    b=00; [ "$fmt" = ron ] && b=01
    "$SWIRL" reward --demos fixtures/demos/gridworld --segmentation "$gen/seg-gridworld.json" \
        --model gridworld --preset gridworld --out "$gen/rm.$fmt" > /dev/null
    prefix "$b" "$gen/rm.$fmt" "$out/rewards/maxent-gridworld.$fmt"
done

# Experiment files (with and without --quick) and maps.
for f in envs/*.ron; do
    n=$(basename "$f" .ron)
    prefix 00 "$f" "$out/experiment/$n"
    prefix 01 "$f" "$out/experiment/$n-quick"
done
cp crates/swirl-envs/maps/*.txt "$out/map/"
du -sh "$out"/*
