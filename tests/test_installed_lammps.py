"""The -DLAMMPS_DIR build path against a LAMMPS installed from source (any MPI).

Runs only where VCSPH_LAMMPS_DIR names such an install (prefix with lib/cmake/LAMMPS and
bin/lmp, built with PKG_PLUGIN; VCSPH_MPIRUN optionally, e.g. "/usr/bin/mpirun
--allow-run-as-root -np 2"; VCSPH_LAMMPS_SRC=<lammps-src>/src for installs before 2022,
which leave out the fmt headers); elsewhere it is reported as skipped, not passed. Measured
here with Debian's LAMMPS 4Feb2025 source and with LAMMPS 29Sep2021 update 2 (Debian
bookworm source), Open MPI, 2 ranks: thermo equal to the wheel's reference log within 1e-6.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from vcsph.analysis import read_thermo

PREFIX = os.environ.get("VCSPH_LAMMPS_DIR")


@pytest.mark.skipif(not PREFIX, reason="VCSPH_LAMMPS_DIR not set (no LAMMPS installed from source)")
def test_build_and_run_against_installed_lammps(tmp_path):
    build = tmp_path / "build"
    # configure as a user of that LAMMPS would: its MPI first on PATH, not the venv's MPICH
    venv = str(Path(sys.executable).parent)
    path = ":".join(p for p in os.environ["PATH"].split(":") if p != venv)
    cenv = dict(os.environ, PATH=path)
    cmake = shutil.which("cmake", path=path) or "cmake"
    src = os.environ.get("VCSPH_LAMMPS_SRC")  # LAMMPS src folder, for installs before 2022
    extra = [f"-DLAMMPS_SOURCE_DIR={src}"] if src else []
    subprocess.run([cmake, "-S", str(ROOT), "-B", str(build), f"-DLAMMPS_DIR={PREFIX}"] + extra, check=True, env=cenv)
    subprocess.run([cmake, "--build", str(build), "-j2"], check=True, env=cenv)
    deck = f"plugin load {build / 'vcsphplugin.so'}\n" + (ROOT / "examples/hydrostatic/in.hydrostatic").read_text()
    (tmp_path / "in.h").write_text(deck)
    env = dict(os.environ, LD_LIBRARY_PATH=f"{PREFIX}/lib")
    # that LAMMPS's own launcher (the venv's MPICH mpirun cannot start an Open MPI binary)
    mpirun = os.environ.get("VCSPH_MPIRUN")
    cmd = [f"{PREFIX}/bin/lmp", "-in", "in.h", "-log", "log.h", "-var", "nsteps", "300"]
    if mpirun:
        cmd = mpirun.split() + cmd
    p = subprocess.run(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert p.returncode == 0, p.stdout[-3000:]
    a = read_thermo(tmp_path / "log.h")[-1]
    ref = sorted((ROOT / "examples/hydrostatic").glob("log.*.hydrostatic.g++.1"))[-1]
    b = read_thermo(ref)[-1]
    n = len(a["Step"])
    assert n >= 3
    for c in ("f_sph[1]", "f_sph[2]", "f_sph[3]", "KinEng"):
        # another LAMMPS build and MPI: the same tolerance as tests/test_examples.py
        assert np.allclose(a[c], b[c][:n], rtol=1e-6, atol=1e-6 * np.abs(b[c][:n]).max()), c
