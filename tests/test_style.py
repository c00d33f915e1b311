"""The C++ sources keep the repository's .clang-format (the settings of LAMMPS's own)."""
import subprocess

import pytest

from conftest import BIN, ROOT

SOURCES = sorted(p for d in ("src/USER-VCSPH", "tests/cpp") for p in (ROOT / d).glob("*.[ch]*"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_cpp_source_is_clang_formatted(path):
    # the pinned clang-format (Makefile) reports each line it would change; reformat with
    # .venv/bin/clang-format -i FILE
    p = subprocess.run([str(BIN / "clang-format"), "--dry-run", "--Werror", str(path)], cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
    assert p.returncode == 0, p.stdout[-3000:]
