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


def run_measured(deck, workdir):
    """run_lmp, then (screen output, last thermo block of `log`, loop_time tuple (wall s,
    ranks, steps, atoms)); stops with the output's tail if lmp failed."""
    from vcsph import analysis

    p = run_lmp(deck, workdir)
    if p.returncode:
        raise RuntimeError(f"lmp failed ({p.returncode}) in {workdir}:\n{p.stdout[-2000:]}")
    return p.stdout, analysis.read_thermo(Path(workdir) / "log")[-1], analysis.loop_time(p.stdout)


def write_table(lines, md_name, heading):
    """Print the Markdown table `lines` and write bench/<md_name> as heading + table; returns
    the table text."""
    table = "\n".join(lines)
    print(table)
    (Path(__file__).resolve().parent / md_name).write_text(heading + table + "\n")
    return table
