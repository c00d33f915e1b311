"""Print the paths CMake needs to build against the `lammps` wheel.

Uses find_spec so that lammps/__init__.py (which needs libmpi) is not run.
"""
import importlib.metadata as md
import importlib.util
import os
import sys

spec = importlib.util.find_spec("lammps")
if spec is None or not spec.submodule_search_locations:
    sys.exit(1)
pkg = spec.submodule_search_locations[0]
inc = os.path.join(pkg, "include", "lammps")
lib = os.path.join(pkg, "liblammps.so.0")
mpi_inc = mpi_lib = None
for f in md.files("mpich") or []:
    p = os.path.realpath(str(f.locate()))
    if p.endswith(os.path.join("include", "mpi.h")):
        mpi_inc = os.path.dirname(p)
    elif os.path.basename(p) == "libmpi.so.12":
        mpi_lib = p
if not (os.path.isdir(inc) and os.path.exists(lib) and mpi_inc and mpi_lib):
    sys.exit(1)
print(inc, lib, mpi_inc, mpi_lib, sep="\n")
