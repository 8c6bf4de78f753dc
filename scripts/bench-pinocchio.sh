#!/usr/bin/env bash
# Reference timings of Pinocchio on this machine, to set beside the project's own rigid-body kernel:
# ns per call of crba (with the lower triangle of M filled in), nonLinearEffects, both at the same
# q, rnea and computeGeneralizedGravity on reference/panda.urdf (scripts/bench_pinocchio.cpp says
# how each is timed). Prints the minimum and the median over rounds, then M(q0), nle(q0, v),
# rnea(q0, v, a) and g(q0) with 17 significant digits to check against the kernel's values.
#
#   scripts/bench-pinocchio.sh [rounds]      (default 50 rounds of 200000 calls per quantity)
#
# Needs only g++, python3 and pip. Pinocchio comes from its PyPI wheel (`pin`) in a venv at
# $PIN_VENV (default /tmp/pin-venv, made on first use); the wheels ship headers and shared
# libraries under a `cmeel.prefix` directory in site-packages, and cmeel-eigen and
# cmeel-urdfdom-headers add the headers that the runtime wheels leave out. The benchmark is built
# twice in $PIN_BUILD (default /tmp/bench-pinocchio): with -O3 -DNDEBUG for the portable x86-64
# baseline, as the project's release build is, and with -march=native added. Pinocchio's
# algorithms are compiled into the benchmark with those flags; only the URDF parser runs from the
# wheel's libpinocchio_parsers. Each build takes about two minutes and is redone only when it is
# older than the source, this script or the installed Pinocchio. The machine may be busy: the
# minimum is the number to compare.
set -euo pipefail
cd "$(dirname "$0")/.."

rounds=${1:-50}
calls=200000
venv=${PIN_VENV:-/tmp/pin-venv}
build=${PIN_BUILD:-/tmp/bench-pinocchio}
urdf=reference/panda.urdf

# the venv's cmeel.prefix, or nothing
cmeel_prefix() {
  "$venv/bin/python" -m cmeel cmake 2>/dev/null | tr ':' '\n' | grep -m1 'cmeel\.prefix$' ||
    find "$venv"/lib/python3*/site-packages -maxdepth 1 -name cmeel.prefix -print -quit 2>/dev/null
}

has_headers() {
  [ -n "$1" ] && [ -f "$1/include/pinocchio/config.hpp" ] &&
    [ -f "$1/include/eigen3/Eigen/Core" ] && [ -f "$1/include/urdfdom_headers/urdf_model/model.h" ]
}

[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
prefix=$(cmeel_prefix || true)
if ! has_headers "$prefix"; then
  echo "installing pin, cmeel-eigen and cmeel-urdfdom-headers into $venv"
  "$venv/bin/pip" install --quiet pin cmeel-eigen cmeel-urdfdom-headers
  prefix=$(cmeel_prefix)
  if ! has_headers "$prefix"; then
    echo "no Pinocchio, Eigen or urdfdom headers under '$prefix'" >&2
    exit 1
  fi
fi
config=$prefix/include/pinocchio/config.hpp
echo "Pinocchio $(sed -n 's/^# *define PINOCCHIO_VERSION "\(.*\)"/\1/p' "$config") from $prefix"

# The definitions that Pinocchio's CMake targets pinocchio_headers and pinocchio_parsers give
# their users, except PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION (see bench_pinocchio.cpp).
targets=$prefix/lib/cmake/pinocchio/pinocchioTargets.cmake
cppflags=(-I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom"
  -I"$prefix/include/urdfdom_headers")
for target in pinocchio_headers pinocchio_parsers; do
  block="/^set_target_properties(pinocchio::$target /,/^)/"
  list=$(sed -n "${block}s/.*INTERFACE_COMPILE_DEFINITIONS \"\(.*\)\"/\1/p" "$targets")
  IFS=';' read -ra defines <<<"$list"
  for define in "${defines[@]}"; do
    [ "$define" = PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION ] || cppflags+=("-D$define")
  done
done
# libpinocchio_parsers finds its own dependencies (urdfdom, boost, coal, ...) beside it
ldflags=(-L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_parsers -lpinocchio_default)

mkdir -p "$build"
declare -A flags=([baseline]="-O3 -DNDEBUG" [native]="-O3 -DNDEBUG -march=native")
for name in baseline native; do
  bin=$build/bench_pinocchio_$name
  if [ "$bin" -nt scripts/bench_pinocchio.cpp ] && [ "$bin" -nt scripts/bench-pinocchio.sh ] &&
    [ "$bin" -nt "$config" ]; then
    echo "up to date: $bin"
    continue
  fi
  start=$(date +%s%N)
  # shellcheck disable=SC2086 # the flags are words
  g++ -std=c++17 ${flags[$name]} "${cppflags[@]}" scripts/bench_pinocchio.cpp "${ldflags[@]}" \
    -o "$bin"
  ms=$((($(date +%s%N) - start) / 1000000))
  printf 'built %s (g++ %s) in %d.%d s\n' "$bin" "${flags[$name]}" $((ms / 1000)) \
    $((ms % 1000 / 100))
done

for name in baseline native; do
  echo
  echo "=== $name: g++ ${flags[$name]} ==="
  "$build/bench_pinocchio_$name" "$urdf" "$rounds" "$calls"
done
