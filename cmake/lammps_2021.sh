#!/usr/bin/env bash
# Build LAMMPS 29Sep2021 (update 2, Debian bookworm's source package) with KOKKOS (Serial and
# OpenMP), PLUGIN, shared library and Open MPI into a cache folder, for
# tests/test_installed_lammps.py: the second LAMMPS the styles build against (vcsph_compat.h),
# "built from source with KOKKOS and Open MPI". Debian strips the bundled lib/kokkos from its
# LAMMPS source; the Kokkos that 29Sep2021 needs (3.4.01) is packages/kokkos of bookworm's
# trilinos 13.2.0 source. Idempotent: an existing install with KOKKOS is reused.
#   cmake/lammps_2021.sh <cache-dir>   -> <cache-dir>/install (bin/lmp), <cache-dir>/src (src/)
# Needs root for apt-get (deb-src entry, Open MPI). About 5 minutes on 2 cores the first time.
set -euo pipefail
CACHE=${1:?usage: lammps_2021.sh <cache-dir>}
VERSION=20220106.git7586adbb6a+ds1-2
TRILINOS=13.2.0-4
PREFIX=$CACHE/install
if [ -x "$PREFIX/bin/lmp" ] && [ -f "$CACHE/src/src/fmt/format.h" ] && [ -f "$PREFIX/lib/libkokkoscore.so" ]; then
  echo "lammps_2021: reusing $PREFIX"
  exit 0
fi
mkdir -p "$CACHE"
cd "$CACHE"
# Debian's Open MPI, not the MPICH of the Python venv that may come first on PATH
if [ ! -x /usr/bin/mpicxx ] || [ ! -x /usr/bin/mpirun ]; then
  apt-get update -qq && apt-get install -y -qq libopenmpi-dev openmpi-bin
fi
if ! ls lammps_*.orig.tar.xz > /dev/null 2>&1 || [ ! -d kokkos-3.4.01 ]; then
  if ! grep -rqs "deb-src" /etc/apt/sources.list /etc/apt/sources.list.d/; then
    printf 'Types: deb-src\nURIs: http://deb.debian.org/debian\nSuites: bookworm\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
      > /etc/apt/sources.list.d/vcsph-src.sources
  fi
  apt-get update -qq
fi
if ! ls lammps_*.orig.tar.xz > /dev/null 2>&1; then
  apt-get source -qq --download-only "lammps=$VERSION"
fi
if [ ! -d kokkos-3.4.01 ]; then
  # 166 MB; only packages/kokkos is kept
  apt-get source -qq --download-only "trilinos=$TRILINOS"
  rm -rf trilinos-x && mkdir trilinos-x
  tar xzf trilinos_*.orig.tar.gz -C trilinos-x --strip-components=2 --wildcards '*/packages/kokkos/*'
  grep -q "Kokkos_VERSION_MINOR 4" trilinos-x/kokkos/CMakeLists.txt
  mv trilinos-x/kokkos kokkos-3.4.01
  rm -rf trilinos-x trilinos_*
fi
rm -rf src build
mkdir src
tar xf lammps_*.orig.tar.xz -C src --strip-components=1
cp -r kokkos-3.4.01 src/lib/kokkos
cmake -S src/cmake -B build -DCMAKE_BUILD_TYPE=Release -DPKG_PLUGIN=on -DBUILD_SHARED_LIBS=on \
  -DBUILD_MPI=on -DPKG_PYTHON=off -DMPI_CXX_COMPILER=/usr/bin/mpicxx \
  -DPKG_KOKKOS=on -DKokkos_ENABLE_SERIAL=on -DKokkos_ENABLE_OPENMP=on -DBUILD_OMP=on \
  -DCMAKE_INSTALL_PREFIX="$PREFIX" > cmake.log
rm -rf "$PREFIX"
cmake --build build -j 2 > build.log
cmake --install build > install.log
echo "lammps_2021: installed $PREFIX (KOKKOS)"
