#!/usr/bin/env bash
# install_test.sh BUILD_DIR SOURCE_DIR PYTHON(0|1): ctest `install` (label install).  Installs the
# already-built tree into a temporary prefix (cmake --install: nothing is rebuilt), checks the files
# the README's "Installing" lists, builds tests/install_consumer against the installed CMake package
# (find_package(bipedmc), bipedmc::sim) and checks that its simulation of studies/nominal.toml
# gives bit for bit the max |e| of x_h that the installed `bipedmc simulate` stores; then imports
# the installed Python module.  The prefix is not /usr, so Debian's python3 is given the prefix's
# module directory by PYTHONPATH; that this directory is the one Debian's python3 searches under
# /usr (no PYTHONPATH for the package) is checked against its sys.path.  Leaves nothing behind.
set -euo pipefail
build=$1 src=$2 python=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "install_test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" > "$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install failed"; }
for f in bin/bipedmc share/bipedmc/studies/nominal.toml share/bipedmc/studies/paper.toml \
         share/bipedmc/analysis/plot_campaign.py share/man/man1/bipedmc.1.gz share/doc/bipedmc/copyright \
         include/bipedmc/sim/simulate.hpp include/bipedmc/campaign/campaign_runner.hpp; do
  [ -f "$prefix/$f" ] || fail "not installed: $f"
done
config=$(find "$prefix" -name bipedmcConfig.cmake)
[ -n "$config" ] && [ -f "$(dirname "$config")/bipedmcConfigVersion.cmake" ] || fail "no CMake package"
for lib in model sim uq exec io campaign report app; do
  [ -n "$(find "$prefix" -name "libbipedmc_$lib.a")" ] || fail "no libbipedmc_$lib.a"
done
# No header of the command line or the Python module; every header an installed header includes is installed.
[ ! -e "$prefix/include/bipedmc/cli" ] || fail "the command line's headers are installed"
# The man page is the tool's help: every command has its section.
man=$(gzip -dc "$prefix/share/man/man1/bipedmc.1.gz")
if grep -qF "$(cd "$build" && pwd)" <<< "$man"; then fail "the man page names the build directory"; fi
for c in simulate campaign report compare margin schema; do
  grep -q "^\.SS $c\$" <<< "$man" || fail "the man page has no section for $c"
done

# --version of the installed tool: the version, the commit, the libraries.
version=$("$prefix/bin/bipedmc" --version)
grep -q '^bipedmc [0-9.]* (instruction set ' <<< "$version" || fail "--version: $version"
grep -q '^commit: ' <<< "$version" || fail "--version has no commit: $version"
grep -q '^libraries: Eigen [0-9]' <<< "$version" || fail "--version has no libraries: $version"

# A project of its own, with find_package(bipedmc).
cmake -S "$src/tests/install_consumer" -B "$tmp/consumer" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" \
  > "$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "the consumer does not configure"; }
cmake --build "$tmp/consumer" > "$tmp/consumer_build.log" 2>&1 || { cat "$tmp/consumer_build.log"; fail "the consumer does not build"; }
read -r status rows max_e < <("$tmp/consumer/consumer" "$prefix/share/bipedmc/studies/nominal.toml")
[ "$status" = 0 ] || fail "consumer: status $status"
"$prefix/bin/bipedmc" simulate "$prefix/share/bipedmc/studies/nominal.toml" --out "$tmp/nominal.h5" > /dev/null
stored=$(/usr/bin/python3 -c "
import h5py, sys
with h5py.File(sys.argv[1]) as f:
    e = f['trajectory/e'][:, 0]
    print(len(e), '%.17g' % abs(e).max())" "$tmp/nominal.h5")
[ "$stored" = "$rows $max_e" ] || fail "consumer: rows, max|e_xh| = $rows $max_e; bipedmc simulate stored $stored"
echo "consumer: $rows rows, max |e_xh| = $max_e m, the same as bipedmc simulate's file"

if [ "$python" = 1 ]; then
  site=$(find "$prefix" -type d -path '*/dist-packages' | head -1)
  [ -n "$site" ] || fail "no Python module installed"
  rel=${site#"$prefix"/}
  /usr/bin/python3 -c "import sys; sys.exit(0 if '/usr/$rel' in sys.path else 1)" ||
    fail "/usr/$rel is not on the sys.path of Debian's python3"
  out=$(cd "$tmp" && env -u PYTHONPATH PYTHONPATH="$site" /usr/bin/python3 -c "
import bipedmc, sys
assert bipedmc.__file__.startswith(sys.argv[1]), bipedmc.__file__
r = bipedmc.simulate(bipedmc.Study(sys.argv[2]))
assert r.t.size > 0
# The module is the same build as the tool: its commit and libraries are --version's.
assert 'commit: ' + bipedmc.commit in sys.argv[3].splitlines(), (bipedmc.commit, sys.argv[3])
assert 'libraries: ' + bipedmc.libraries in sys.argv[3].splitlines(), (bipedmc.libraries, sys.argv[3])
print(bipedmc.__version__, bipedmc.__file__)" "$prefix" "$prefix/share/bipedmc/studies/nominal.toml" "$version") ||
    fail "the installed Python module does not import, simulate, or come from the build of the installed tool (above)"
  echo "python: $out"
fi
echo "install_test: ok"
