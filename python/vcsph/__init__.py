"""VCSPH: volume-controllable PCISPH for LAMMPS.

Installing this package makes `lmp` and `import lammps` load the plugin
(entry point group `lammps.plugins`). Submodules:
  scenes   - deck builders (dam break, hydrostatic column); they write examples/
  analysis - thermo logs, dumps, dam-break front against the reference data, plots
  lattice  - independent NumPy kernels and lattice sums, wall standoff
  demo     - the main demo (`make demo`)
"""
from ._plugin import plugin_dir, plugin_path  # noqa: F401

__version__ = "0.1.0"


def load(lmp):
    """Load the plugin into a lammps.lammps instance if it is not loaded yet."""
    if any(name == "vcsph" and style == "fix" for style, name in lmp.available_plugins()):
        return
    path = plugin_path()
    if path is None:
        raise RuntimeError("vcsphplugin.so not found; reinstall the vcsph package")
    lmp.command(f"plugin load {path}")
