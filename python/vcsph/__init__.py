"""VCSPH: volume-controllable PCISPH for LAMMPS.

Installing this package makes `lmp` and `import lammps` load the plugin
(entry point group `lammps.plugins`). Submodules:
  scenes   - deck builders (dam break, hydrostatic column, bucket, Rayleigh-Taylor, two-layer
             column; granular: column collapse, sand pile, instant snow, cohesive cut); they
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
    """Load the plugin into a lammps.lammps instance unless all its styles are loaded (after
    `plugin unload pair vcsph` the others stay; LAMMPS's plugin load then adds the missing one
    and leaves the loaded ones as they are)."""
    if not hasattr(lmp, "available_plugins"):
        raise TypeError(f"vcsph.load: expects a lammps.lammps instance, got {type(lmp).__name__}")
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
