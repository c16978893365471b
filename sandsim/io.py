"""Dataset provenance and atomic netCDF writing."""

import datetime as _dt
import functools
import hashlib
import json
import os
import re
import subprocess
import tempfile
from pathlib import Path

from ._version import BUILD_COMMIT, __version__

PAPER_REFERENCE = (
    "Deshpande V.S., McMeeking R.M., Wadley H.N.G., Evans A.G. (2009). Constitutive model for "
    "predicting dynamic interactions between soil ejecta and structural panels. "
    "J. Mech. Phys. Solids 57, 1139-1164. doi:10.1016/j.jmps.2009.05.001"
)


@functools.cache
def git_commit():
    """The git commit of the sandsim sources in use.

    In a git checkout of sandsim (an editable install), its HEAD (12 hex
    digits, ``+dirty`` with uncommitted changes to tracked files) when the
    process first asks; otherwise the commit the installed package was built
    from (written at build time, :data:`sandsim._version.BUILD_COMMIT`), or
    "unknown".  Read once per process: it takes three git calls (about 7 ms,
    a sixth of a default slug run), and a process runs the code it imported,
    whatever the checkout becomes later.
    """
    here = Path(__file__).resolve().parent
    try:
        top = subprocess.run(["git", "-C", str(here), "rev-parse", "--show-toplevel"],
                             capture_output=True, text=True, timeout=5, check=True).stdout.strip()
        # only sandsim's own checkout counts, not a repository that happens to contain site-packages
        if top and Path(top).resolve() / "sandsim" == here:
            head = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"],
                                  capture_output=True, text=True, timeout=5, check=True).stdout.strip()
            dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                                   capture_output=True, text=True, timeout=5, check=True).stdout.strip()
            if head:
                return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return BUILD_COMMIT


RATIONAL_POWER = re.compile(r"(?<=[A-Za-z])(-?[0-9]+)/([0-9]+)(?![0-9])")
"""A UDUNITS-style rational power such as the ``kg-1/3`` of a scaled distance (m kg-1/3)."""


def unit_registry():
    """pint's registry for sandsim's unit strings, made pint's application registry (which pint-xarray uses).

    sandsim writes CF (UDUNITS) units: ``m s-1``, ``kg m-3``, ``1``, and
    ``m kg-1/3`` for the scaled distance.  Plain pint cannot read the powers;
    cf_xarray's registry (``import cf_xarray.units``) can, and sets itself as
    the application registry; this adds rational powers to it.  After this
    call ``ds.pint.quantify()`` works on every sandsim dataset.  Needs the
    ``analysis`` extra (cf_xarray, pint, pint-xarray).
    """
    try:
        import cf_xarray.units as cf_units
    except ImportError as exc:
        raise ImportError("reading sandsim's units with pint needs cf_xarray and pint: "
                          "pip install 'sandsim[analysis]'") from exc
    registry = cf_units.units
    if not any(getattr(p, "__name__", "") == "_rational_powers" for p in registry.preprocessors):
        def _rational_powers(text):
            return RATIONAL_POWER.sub(r"**(\1/\2)", text)

        # before cf_xarray's own power rule, which would read kg-1/3 as kg**-1 / 3
        registry.preprocessors.insert(1, _rational_powers)
    import pint

    pint.set_application_registry(registry)
    return registry


def open_dataset(path, units=True, **kwargs):
    """``xarray.load_dataset(path)`` (read into memory, file closed), ready for cf_xarray and pint-xarray.

    With ``units=True`` (default) pint's registry reads sandsim's CF unit
    strings (:func:`unit_registry`), so ``ds.pint.quantify()`` works; cf_xarray
    finds the time axis (``ds.cf.axes``) from the files' own attributes.
    """
    import xarray as xr

    if units:
        unit_registry()
    return xr.load_dataset(path, **kwargs)


def config_hash(config):
    """A stable SHA-256 of a JSON-serialisable configuration (sorted keys)."""
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def provenance_attrs(title, history=None):
    """CF-1.10 global attributes shared by every sandsim dataset."""
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    return {
        "Conventions": "CF-1.10",
        "title": title,
        "source": f"sandsim {__version__} (git {git_commit()})",
        "history": history or f"{now}: created by sandsim {__version__}",
        "references": PAPER_REFERENCE,
        "sandsim_version": __version__,
    }


def netcdf_safe_attrs(attrs):
    """Attributes netCDF can store: bools -> int, None -> 'none', nested -> JSON."""
    safe = {}
    for key, value in attrs.items():
        if isinstance(value, bool):
            safe[key] = int(value)
        elif value is None:
            safe[key] = "none"
        elif isinstance(value, (dict, list, tuple)):
            safe[key] = json.dumps(value, default=str)
        else:
            safe[key] = value
    return safe


def write_netcdf(ds, path):
    """Write ``ds`` to ``path`` atomically: a temporary file in the same folder, then rename.

    An interrupted write leaves at most a stray ``.tmp`` file, never a
    valid-looking partial result under ``path``.
    """
    path = Path(path)
    if path.is_symlink():
        # write through the link: replacing it would turn a link into a regular file
        path = Path(os.path.realpath(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = ds.copy()
    ds.attrs = netcdf_safe_attrs(ds.attrs)
    for name in ds.variables:
        ds[name].attrs = netcdf_safe_attrs(ds[name].attrs)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        # mkstemp makes the file 0600; give it the usual permissions (honouring the umask)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
