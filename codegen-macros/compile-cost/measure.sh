#!/usr/bin/env bash
# What `#[metric(file = "kerr.metric")]` adds to a build (codegen-macros/README.md):
# 1. this crate alone, its dependencies already built: the Kerr-Schild Kerr items from the
#    attribute vs from the checked-in generated module (best of 5, release and dev);
# 2. clean release builds of the crate and all its dependencies, with and without the
#    attribute (without it, `codegen-macros`, `cas` and `syn` are not built at all).
# Prints wall-clock and CPU (user + system) seconds; CPU time is the steadier figure on a
# shared machine. Usage: codegen-macros/compile-cost/measure.sh   (honours CARGO_TARGET_DIR)
set -euo pipefail
cd "$(dirname "$0")"
run() { # "wall cpu" seconds of `cargo build -q $@`
    /usr/bin/time -f '%e %U %S' -o /tmp/measure-time.$$ cargo build -q "$@"
    awk '{ printf "%.2f %.2f", $1, $2 + $3 }' /tmp/measure-time.$$
}
best() { # best-of-5 "wall cpu" after touching the source
    local w=999 c=999 a b
    for _ in 1 2 3 4 5; do
        touch src/lib.rs
        read -r a b <<<"$(run "$@")"
        w=$(echo "if ($a < $w) $a else $w" | bc); c=$(echo "if ($b < $c) $b else $c" | bc)
    done
    printf '%.2f %.2f' "$w" "$c"
}
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
for profile in release dev; do
    cargo build -q --profile=$profile && cargo build -q --profile=$profile --features macro
    read -r bw bc <<<"$(best --profile=$profile)"
    read -r mw mc <<<"$(best --profile=$profile --features macro)"
    printf '%-7s crate only, wall: module %s s, #[metric] %s s, added %.2f s; cpu: %s s, %s s, added %.2f s\n' \
        "$profile" "$bw" "$mw" "$(echo "$mw - $bw" | bc)" "$bc" "$mc" "$(echo "$mc - $bc" | bc)"
done
for features in "" "--features macro"; do
    cargo clean -q
    read -r w c <<<"$(run --release $features)"
    printf 'release clean build %-17s wall %s s, cpu %s s\n' "${features:-(module)}" "$w" "$c"
done
rm -f /tmp/measure-time.$$
