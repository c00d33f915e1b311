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


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_cpp_lines_fit_the_column_limit(path):
    # .clang-format's ColumnLimit 100 (LAMMPS's): clang-format leaves long comments as they are
    # (a review found ten lines of 101-120 columns), so the limit is checked here
    long = [k + 1 for k, line in enumerate(path.read_text().splitlines()) if len(line) > 100]
    assert not long, f"{path.name}: lines over 100 columns: {long}"
