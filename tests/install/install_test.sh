#!/bin/bash
# Installs the build into a scratch prefix (cmake --install) and runs the installed headstart on
# its installed configs/smoke.ini (and demos.ini, dry) from outside the build tree, checks that it read the installed
# URDFs and that a robot project finds the policy header with find_package(headstart); then
# builds the .deb with CPack, checks its Depends name the Debian packages of the linked
# libraries, unpacks it into a scratch root and runs smoke.ini from there.
set -euo pipefail
build=$1
make_program=$2
scratch=$(mktemp -d /tmp/headstart_install.XXXXXX)
trap 'rm -rf "$scratch"' EXIT
fail() { echo "install_test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
prefix=$scratch/prefix
cd "$scratch"
env -u HEADSTART_ASSETS "$prefix/bin/headstart" run "$prefix/share/headstart/configs/smoke.ini" \
  --set scripted.episodes=1 --quiet --out "$scratch/run1" 2>"$scratch/run1.log" || fail "installed run failed: $(cat "$scratch/run1.log")"
[ -f run1/results.h5 ] || fail "no results.h5 from the installed copy"
grep -q "^file urdf [0-9a-f]* $prefix/share/headstart/assets/robots/kidsize.urdf$" run1/provenance.txt \
  || fail "the installed copy did not read its installed assets: $(grep urdf run1/provenance.txt)"
# The installed demos.ini finds the installed demonstrations (its expert_file is relative).
env -u HEADSTART_ASSETS "$prefix/bin/headstart" run "$prefix/share/headstart/configs/demos.ini" \
  --set run.seeds=1 --dry-run >"$scratch/demos.log" 2>&1 || fail "installed demos.ini failed: $(cat "$scratch/demos.log")"
grep -q "^results: " "$scratch/run1.log" || fail "--quiet did not print where the results went"
head -1 "$prefix/share/man/man1/headstart.1" | grep -q '^\.TH HEADSTART 1' || fail "no man page"
for f in bin/headstart include/headstart/policy.hpp share/headstart/tools/plot_head.py \
         share/headstart/tools/plot_dribble.py share/headstart/tools/plot_difficulty.py \
         share/cmake/headstart/headstartConfig.cmake; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done

# A robot project: only the header, through the package config.
mkdir robot
cat > robot/CMakeLists.txt <<'CMAKE'
cmake_minimum_required(VERSION 3.22)
project(robot LANGUAGES CXX)
find_package(headstart 0.1 REQUIRED)
add_executable(robot robot.cpp)
target_link_libraries(robot PRIVATE headstart::policy)
CMAKE
cat > robot/robot.cpp <<'CPP'
#include "headstart/policy.hpp"
int main() { return headstart::policy::kFormatVersion == 2 ? 0 : 1; }
CPP
cmake -S robot -B robot/build -G Ninja -DCMAKE_MAKE_PROGRAM="$make_program" -DCMAKE_PREFIX_PATH="$prefix" >robot.log 2>&1 \
  || fail "find_package(headstart) failed: $(cat robot.log)"
cmake --build robot/build >>robot.log 2>&1 || fail "robot build failed: $(cat robot.log)"
robot/build/robot || fail "robot program failed"

# The .deb.
(cd "$build" && cpack -G DEB -B "$scratch/deb" >"$scratch/cpack.log" 2>&1) || fail "cpack failed: $(cat "$scratch/cpack.log")"
deb=$(ls "$scratch"/deb/*.deb)
depends=$(dpkg-deb -f "$deb" Depends)
for package in libbullet libhdf5 libboost-program-options liburdfdom libssl; do
  echo "$depends" | grep -q "$package" || fail "Depends lacks $package: $depends"
done
dpkg-deb -x "$deb" "$scratch/root"
env -u HEADSTART_ASSETS "$scratch/root/usr/bin/headstart" run "$scratch/root/usr/share/headstart/configs/smoke.ini" \
  --quiet --out "$scratch/run2" 2>"$scratch/run2.log" || fail "run from the .deb failed: $(cat "$scratch/run2.log")"
[ -f run2/results.h5 ] || fail "no results.h5 from the .deb's copy"
grep -q "$scratch/root/usr/share/headstart/assets/robots/robosapien.urdf" run2/provenance.txt \
  || fail "the .deb's copy did not read its own assets"
echo "install_test: installed copy, find_package(headstart) and the .deb ($(basename "$deb"); Depends: $depends) work"
