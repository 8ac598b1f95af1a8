#!/usr/bin/env bash
# deb_test.sh BUILD_DIR SOURCE_DIR: ctest `deb_package` (label package).  Builds the Debian packages
# of the already-built tree (cpack -G DEB into a temporary directory), lists them
# (dpkg-deb --contents), checks them with lintian (every tag it reports must be one that
# packaging/lintian-explained.txt explains, see packaging/README.md), extracts them (dpkg -x) and
# runs the extracted bipedmc --version and one simulate, and imports the extracted Python module.
# Leaves nothing behind.
set -euo pipefail
build=$1 src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "deb_test: $*" >&2; exit 1; }

cpack --config "$build/CPackConfig.cmake" -G DEB -B "$tmp/pkg" > "$tmp/cpack.log" 2>&1 ||
  { cat "$tmp/cpack.log"; fail "cpack -G DEB failed"; }
shopt -s nullglob
debs=("$tmp"/pkg/*.deb)
[ ${#debs[@]} -ge 2 ] || { cat "$tmp/cpack.log"; fail "expected the packages bipedmc and libbipedmc-dev, got ${debs[*]}"; }
for deb in "${debs[@]}"; do
  echo "== $(basename "$deb")"
  dpkg-deb --info "$deb" | grep -E '^ (Package|Version|Architecture|Depends|Section):'
  dpkg-deb --contents "$deb" > "$tmp/contents"
  [ -s "$tmp/contents" ] || fail "$deb is empty"
  dpkg -x "$deb" "$tmp/root"
done
dpkg-deb --contents "$tmp"/pkg/bipedmc_*.deb > "$tmp/bipedmc.contents"
grep -q '\./usr/bin/bipedmc$' "$tmp/bipedmc.contents" || fail "bipedmc has no /usr/bin/bipedmc"
grep -q '\./usr/share/man/man1/bipedmc\.1\.gz$' "$tmp/bipedmc.contents" || fail "bipedmc has no man page"
dpkg-deb --contents "$tmp"/pkg/libbipedmc-dev_*.deb > "$tmp/dev.contents"
grep -q 'bipedmcConfig\.cmake$' "$tmp/dev.contents" || fail "libbipedmc-dev has no CMake package"
# shlibdeps: the runtime package depends on the libraries the executable links (HDF5, OpenMP).
depends=$(dpkg-deb --field "$tmp"/pkg/bipedmc_*.deb Depends)
grep -q 'libhdf5' <<< "$depends" && grep -q 'libgomp1' <<< "$depends" || fail "bipedmc's Depends lacks the shared libraries: $depends"

if command -v lintian > /dev/null; then
  tags=$(awk '!/^#/ && NF { print $1 }' "$src/packaging/lintian-explained.txt" | paste -sd, -)
  lintian --no-tag-display-limit ${tags:+--suppress-tags "$tags"} "${debs[@]}" > "$tmp/lintian.log" 2>&1 || true
  if grep -E '^[EW]: ' "$tmp/lintian.log"; then
    fail "lintian reports what packaging/lintian-explained.txt does not explain (above)"
  fi
  echo "lintian: no unexplained error or warning (suppressed, explained: $tags)"
else
  echo "lintian not installed (.ci/install-deps installs it): not checked"
fi

bin=$tmp/root/usr/bin/bipedmc
"$bin" --version
"$bin" simulate "$tmp/root/usr/share/bipedmc/studies/nominal.toml" --out "$tmp/nominal.h5" > "$tmp/simulate.log" ||
  { cat "$tmp/simulate.log"; fail "the extracted bipedmc simulate failed"; }
[ -s "$tmp/nominal.h5" ] || fail "simulate wrote no file"
site=$tmp/root/usr/lib/python3/dist-packages
if [ -d "$site/bipedmc" ]; then
  (cd "$tmp" && PYTHONPATH="$site" /usr/bin/python3 -c "
import bipedmc, sys
assert bipedmc.__file__.startswith(sys.argv[1]), bipedmc.__file__
print('python3-bipedmc', bipedmc.__version__)" "$site") || fail "the extracted Python module does not import"
fi
echo "deb_test: ok"
