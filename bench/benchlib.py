"""What the bench scripts share: run a deck with the installed `lmp` (the plugin loads itself)."""
import subprocess
import sys
from pathlib import Path


def run_lmp(deck, workdir, name="in.deck"):
    """Write `deck` into workdir (created) and run it on 1 rank with log file `log`; returns
    the CompletedProcess (stdout and stderr together in .stdout)."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / name).write_text(deck)
    return subprocess.run([str(Path(sys.executable).parent / "lmp"), "-in", name, "-log", "log"],
                          cwd=workdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
