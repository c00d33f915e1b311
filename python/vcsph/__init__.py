"""VCSPH: volume-controllable PCISPH for LAMMPS.

Installing this package makes `lmp` and `import lammps` load the plugin
(entry point group `lammps.plugins`). Submodules:
  scenes   - deck builders (dam break, hydrostatic column, bucket, Rayleigh-Taylor, two-layer
             column, bubbles, sloshing, channel; granular: column collapse, sand pile, instant
             snow, snow compaction, cohesive cut); they
             write examples/
  analysis - thermo logs, dumps, dam-break front against the reference data, plots
  lattice  - independent NumPy kernels and lattice sums, wall standoff
  demo     - the main demo (`make demo`)
"""
from ._plugin import plugin_dir, plugin_path  # noqa: F401

__version__ = "0.1.0"


# the styles vcsphplugin.so registers (src/USER-VCSPH/vcsph_plugin.cpp)
STYLES = {("pair", "vcsph"), ("fix", "vcsph"), ("compute", "vcsph/atom")}


def load(lmp):
    """Load the plugin into a lammps.lammps instance (or the one a PyLammps wraps, `.lmp`)
    unless all its styles are loaded (after `plugin unload pair vcsph` the others stay; LAMMPS's
    plugin load then adds the missing one and leaves the loaded ones as they are)."""
    import lammps

    if not isinstance(lmp, lammps.lammps):
        # PyLammps turns unknown attributes into commands, so hasattr does not tell (review)
        inner = getattr(lmp, "__dict__", {}).get("lmp")
        if not isinstance(inner, lammps.lammps):
            raise TypeError(f"vcsph.load: expects a lammps.lammps instance (or a PyLammps), got "
                            f"{type(lmp).__name__}")
        lmp = inner
    # a closed instance listed no plugins and took the load silently (Python user review)
    if getattr(lmp, "lmp", None) is None:
        raise RuntimeError("vcsph.load: this lammps instance is closed (close() or finalize() was "
                           "called); create a new one")
    have = {(style, name) for style, name in lmp.available_plugins()}
    if STYLES <= have:
        return
    path = plugin_path()
    if path is None:
        import os
        raise RuntimeError(f"vcsphplugin.so not found in {os.path.dirname(os.path.abspath(__file__))} (e.g. "
                           "a source tree's python/ on PYTHONPATH hides the installed package); reinstall "
                           "the vcsph package (make setup) or drop it from PYTHONPATH")
    lmp.command(f"plugin load {path}")
