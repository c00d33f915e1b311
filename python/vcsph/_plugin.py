"""Locate the compiled plugin. Imported by LAMMPS's entry-point loader: never raises."""
import os


def plugin_dir():
    """Folder that holds vcsphplugin.so (an empty string if it is missing)."""
    try:
        here = os.path.dirname(os.path.abspath(__file__))
        if os.environ.get("VCSPH_NO_AUTOLOAD", "").strip().lower() not in ("", "0", "no", "false", "off"):
            return ""
        return here if os.path.exists(os.path.join(here, "vcsphplugin.so")) else ""
    except Exception:  # the loader must never break `import lammps`
        return ""


def plugin_path():
    """Full path of vcsphplugin.so, or None."""
    try:
        d = os.path.dirname(os.path.abspath(__file__))
        p = os.path.join(d, "vcsphplugin.so")
        return p if os.path.exists(p) else None
    except Exception:
        return None
