"""Locate the compiled plugin. Imported by LAMMPS's entry-point loader: never raises."""
import os


def _preload_mpi():
    """The lammps wheel ([mpi] extra) links liblammps against the mpich wheel's libmpi.so.12,
    which its import puts only on the LD_LIBRARY_PATH of child processes (its `lmp`), so
    lammps.lammps() in this process could not find it (BUILD-NOTES: "libmpi.so.12: cannot
    open" unless mpi4py was imported first). Load it here when this is that wheel, locally
    (RTLD_LOCAL): liblammps finds it by its soname, and extensions built against another MPI
    (an mpi4py on Open MPI) keep their own symbols. A LAMMPS built from source is left alone."""
    try:
        import ctypes
        import sys
        from importlib import metadata
        if not sys.platform.startswith("linux"):
            return
        if not any("mpich" in r for r in (metadata.requires("lammps") or [])):
            return
        libs = [f for f in (metadata.files("mpich") or []) if f.name == "libmpi.so.12"]
        if libs:
            ctypes.CDLL(str(libs[0].locate()), mode=ctypes.RTLD_LOCAL)
    except Exception:  # no mpich wheel, another MPI: lammps reports what it misses itself
        pass


def plugin_dir():
    """Folder that holds vcsphplugin.so for LAMMPS's automatic loading: an empty string if it
    is missing or VCSPH_NO_AUTOLOAD is set (plugin_path() still gives the file). Called by the
    lammps wheel's entry-point loader when `lammps` is imported, so it also loads the wheel's
    MPI library for this process (_preload_mpi)."""
    _preload_mpi()
    try:
        here = os.path.dirname(os.path.abspath(__file__))
        if os.environ.get("VCSPH_NO_AUTOLOAD", "").strip().lower() not in ("", "0", "no", "false", "off"):
            return ""
        if os.path.exists(os.path.join(here, "vcsphplugin.so")):
            return here
        _say_missing(here)
        return ""
    except Exception:  # the loader must never break `import lammps`
        return ""


_said = []


def _say_missing(here):
    """One line on stderr where the imported package has no plugin: most often the repository's
    python/ on PYTHONPATH, which hides the installed package, and `lmp` then reported only an
    unknown style (Python fuzz pass). stderr, not warnings: -W error must not break the loader."""
    if _said:
        return
    _said.append(here)
    import sys
    sys.stderr.write(f"vcsph: no vcsphplugin.so in {here}, so the vcsph styles are not loaded; a source "
                     "tree's python/ on PYTHONPATH hides the installed package: drop it from "
                     "PYTHONPATH (or run make setup)\n")


def plugin_path():
    """Full path of vcsphplugin.so, or None."""
    try:
        d = os.path.dirname(os.path.abspath(__file__))
        p = os.path.join(d, "vcsphplugin.so")
        return p if os.path.exists(p) else None
    except Exception:
        return None
