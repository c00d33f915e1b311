"""Shared helpers: run decks with the installed `lmp` (the plugin auto-loads)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
sys.path.insert(0, str(ROOT / "python"))


def lmp_cmd(np=1):
    lmp = str(BIN / "lmp")
    if np == 1:
        return [lmp]
    return [str(BIN / "mpirun"), "-np", str(np), lmp]


def run_deck(deck, workdir, np=1, variables=None, name="in.deck", check=True, extra=()):
    """Write `deck` into workdir and run it; return (returncode, log text, stdout)."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / name).write_text(deck)
    cmd = lmp_cmd(np) + ["-in", name, "-log", "log.lammps", "-nocite"] + list(extra)
    for k, v in (variables or {}).items():
        cmd += ["-var", k, str(v)]
    p = subprocess.run(cmd, cwd=workdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=900)
    log = (workdir / "log.lammps").read_text() if (workdir / "log.lammps").exists() else ""
    if check and p.returncode != 0:
        raise AssertionError(f"lmp failed ({p.returncode}):\n{p.stdout[-4000:]}")
    return p.returncode, log, p.stdout


@pytest.fixture
def workdir(tmp_path):
    return tmp_path


@pytest.fixture(scope="session")
def probe(tmp_path_factory):
    """The header-only kernel/table probe, compiled once."""
    exe = tmp_path_factory.mktemp("probe") / "table_probe"
    cxx = shutil.which("g++") or shutil.which("c++")
    subprocess.run([cxx, "-O2", "-std=c++17", f"-I{ROOT / 'src/USER-VCSPH'}",
                    str(ROOT / "tests/cpp/table_probe.cpp"), "-o", str(exe)], check=True)

    def run(*args):
        out = subprocess.run([str(exe)] + [str(a) for a in args], check=True,
                             stdout=subprocess.PIPE, text=True).stdout
        return out

    return run
