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


def run_heap(deck, workdir):
    """A sand-pile deck (vcsph.scenes.sand_pile) run with run_measured and a dump of its final
    state; returns the two flank angles (vcsph.analysis.heap_angles), their mean, steps, wall
    time, atoms, mean iterations and the final kinetic energy over its peak."""
    import numpy as np
    from vcsph import analysis

    deck += "\nwrite_dump all custom dump.final id type x y z vx vy vz c_sph[1]\n"
    _, th, (wall, _, steps, atoms) = run_measured(deck, workdir)
    left, right, _ = analysis.heap_angles(analysis.read_dump(Path(workdir) / "dump.final"))
    return dict(angle=0.5 * (left + right), left=left, right=right, steps=steps, wall=wall,
                atoms=atoms, iters=float(np.mean(th["f_sph[1]"][1:])),
                ke=th["KinEng"][-1] / max(th["KinEng"].max(), 1e-300))


def write_table(lines, md_name, heading):
    """Print the Markdown table `lines` and write bench/<md_name> as heading + table; returns
    the table text."""
    table = "\n".join(lines)
    print(table)
    (Path(__file__).resolve().parent / md_name).write_text(heading + table + "\n")
    return table
