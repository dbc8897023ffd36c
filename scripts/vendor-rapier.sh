#!/usr/bin/env bash
# Re-creates vendor/rapier3d: the rapier3d release named in Cargo.toml's [patch.crates-io]
# note (or the version given as $1), unpacked by cargo from the registry, with
# patches/rapier3d-*.patch applied in name order. Run it to move the patch to a new
# rapier release:
#
#   scripts/vendor-rapier.sh 0.36.1         # re-vendor this release (the diff must apply cleanly)
#   scripts/vendor-rapier.sh 0.37.0         # try a new one; a hunk that fails is reported
#   scripts/vendor-rapier.sh --diff 0.36.1  # after editing vendor/rapier3d: rewrite
#                                           # patches/rapier3d-multibody.patch from the edits
#
# Then build and run the tests: `cargo test --release` here, and rapier's own multibody
# tests with `cargo test --release --manifest-path vendor/rapier3d/Cargo.toml --test multibody_armature`
# (see docs/speed.md).
set -euo pipefail
cd "$(dirname "$0")/.."
mode=apply
if [ "${1:-}" = "--diff" ]; then mode=diff; shift; fi
version="${1:-0.36.1}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# A throw-away crate that depends on exactly that release; `cargo vendor` unpacks it.
mkdir -p "$work/probe/src"
cat > "$work/probe/Cargo.toml" <<TOML
[package]
name = "rapier-vendor-probe"
version = "0.0.0"
edition = "2024"
[dependencies]
rapier3d = "=$version"
TOML
echo 'fn main() {}' > "$work/probe/src/main.rs"
(cd "$work/probe" && cargo vendor --versioned-dirs "$work/vendor" >/dev/null 2>"$work/vendor.log") \
    || { cat "$work/vendor.log" >&2; exit 1; }
src="$work/vendor/rapier3d-$version"
[ -d "$src" ] || { echo "cargo vendor did not unpack rapier3d $version" >&2; exit 1; }
rm -f "$src/.cargo-checksum.json"

if [ "$mode" = diff ]; then
    # Paths a/… and b/… relative to the crate root, so `patch -p1` in vendor/rapier3d applies it.
    (cd "$work" && mv "vendor/rapier3d-$version" a && cp -r "$OLDPWD/vendor/rapier3d" b \
        && { cat "$OLDPWD/patches/README"; diff -ruN -x target -x Cargo.lock a b; } \
            > "$OLDPWD/patches/rapier3d-multibody.patch" || [ $? -eq 1 ])
    echo "wrote patches/rapier3d-multibody.patch ($(grep -c '^+++ ' patches/rapier3d-multibody.patch) files)"
    exit 0
fi

rm -rf vendor/rapier3d
mkdir -p vendor
cp -r "$src" vendor/rapier3d
for p in patches/rapier3d-*.patch; do
    [ -e "$p" ] || continue
    echo "applying $p"
    patch -d vendor/rapier3d -p1 --forward --no-backup-if-mismatch < "$p"
done
echo "vendor/rapier3d is rapier3d $version with $(ls patches/rapier3d-*.patch 2>/dev/null | wc -l) patch(es)"
