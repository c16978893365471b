"""Study inputs through the library's own checks, before any job runs.

:func:`check_slug_points` and :func:`check_charge_runs` set up (but do not
run) every simulation a study will run, with ``sandsim.build_slug`` and
``sandsim.build_charge``, so that a value the library would reject fails
when the study is planned, naming the config key and the value, instead of
failing inside a job.  Building a problem only allocates its mesh (about
0.2 ms for a 240-element slug).
"""

from __future__ import annotations

import re

_NAME = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.]*)(?:\[\d+\])?\s*=")  # "name=" or "name[i]="

#: Library parameter name (as its error messages start) -> config key.
SLUG_KEYS = {
    "rho_init": "slug.rho_init",
    "e": "slug.e",
    "v0": "slug.v0",
    "mass_per_area": "slug.mass_per_area",
    "n_elements": "slug.n_elements",
    "cfl": "slug.solver.cfl",
    "dt_growth": "slug.solver.dt_growth",
    "volume_limit": "slug.solver.volume_limit",
    "stiff_volume_fraction": "slug.solver.stiff_volume_fraction",
}
CHARGE_KEYS = {
    "standoff": "charge.standoffs",
    "standoffs": "charge.standoffs",
    "n_elements_gas": "charge.n_elements_gas",
    "n_elements_sand": "charge.n_elements_sand",
    "gamma": "charge.gamma",
    "cfl": "charge.cfl",
    "shell": "charge.shells",
    "charge_mass": "charge.charge_mass",
    "charge_density": "charge.charge_density",
    "shell_thickness": "charge.shell_thickness",
    "rho_init": "charge.rho_init",
    "e": "charge.e",
    "kappa": "charge.kappa",
    "diameter": "charge.diameter",
}


class ConfigValueError(ValueError):
    """A config value the library rejects; the message names the config key."""


def _config_key(message, keys, fallback):
    match = _NAME.match(str(message))
    name = match.group(1) if match else None
    return keys.get(name, fallback)


def _format_call(function, args, kwargs):
    parts = [repr(a) for a in args] + [f"{k}={v!r}" for k, v in kwargs.items()]
    return f"{function}({', '.join(parts)})"


def check_slug_points(grid, run, build=None):
    """Set up every ``(rho_init, e, v0)`` point of ``grid`` with ``sandsim.build_slug``.

    Parameters
    ----------
    grid : mapping with lists ``rho_init``, ``e``, ``v0``
    run : mapping with ``mass_per_area``, ``n_elements`` and ``solver``
        (keyword arguments of ``sandsim.SolverSettings``)
    build : the function to call (default ``sandsim.build_slug``)

    Raises :class:`ConfigValueError` on the first point the library rejects,
    naming the config key, the point and the library's message.
    """
    import sandsim

    build = build or sandsim.build_slug
    try:
        settings = sandsim.SolverSettings(**run["solver"])
    except (TypeError, ValueError) as exc:
        raise ConfigValueError(f"config key slug.solver: sandsim.SolverSettings rejects {run['solver']}: {exc}") \
            from exc
    for rho_init in grid["rho_init"]:
        for e in grid["e"]:
            for v0 in grid["v0"]:
                kwargs = dict(mass_per_area=run["mass_per_area"], n_elements=run["n_elements"], settings=settings,
                              record_profiles=True)
                try:
                    build(rho_init, e, v0, **kwargs)
                except ValueError as exc:
                    key = _config_key(exc, SLUG_KEYS, "slug")
                    call = _format_call("sandsim.build_slug", (rho_init, e, v0),
                                        dict(mass_per_area=run["mass_per_area"], n_elements=run["n_elements"],
                                             solver=run["solver"]))
                    raise ConfigValueError(f"config key {key}: {call} rejects it: {exc}") from exc


def check_charge_runs(shells, standoffs, options, build=None, cases=None):
    """Set up every charge of ``shells`` with ``sandsim.build_charge`` (``options``: its keyword arguments).

    Options that are None are left to the scene default.  ``cases``: the
    study's runs ``[(label, shell, inputs)]`` (:func:`~sandsim.study.grids.charge_cases`),
    each set up with its own swept inputs; default one run per shell.  Raises
    :class:`ConfigValueError` naming the config key, the shell and the
    library's message.
    """
    import sandsim

    build = build or sandsim.build_charge
    base = {key: value for key, value in options.items() if value is not None}
    if cases is None:
        cases = [(shell, shell, {}) for shell in shells]
    for _, shell, inputs in cases:
        kwargs = dict(base, **inputs)
        try:
            build(shell, list(standoffs), **kwargs)
        except ValueError as exc:
            key = _config_key(exc, CHARGE_KEYS, "charge")
            call = _format_call("sandsim.build_charge", (shell, list(standoffs)), kwargs)
            raise ConfigValueError(f"config key {key}: {call} rejects it: {exc}") from exc


def check_yaml_keys(path):
    """Raise :class:`ConfigValueError` if a mapping in the YAML file ``path`` repeats a key.

    YAML loaders keep the last of repeated keys silently; a config file that
    sets ``n_elements`` twice is almost always a mistake, so it is an error
    naming the key, the file and both lines.
    """
    import yaml

    class _Loader(yaml.SafeLoader):
        pass

    def construct_mapping(loader, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # '<<' merges are expanded by the loader; explicit keys may override them
            key = loader.construct_object(key_node, deep=deep)
            try:
                first = seen.setdefault(key, key_node.start_mark.line + 1)
            except TypeError:
                continue  # unhashable keys are left to the loader's own error
            if first != key_node.start_mark.line + 1:
                raise ConfigValueError(f"config file {path}: key {key!r} appears twice (lines {first} and "
                                       f"{key_node.start_mark.line + 1}); only one may remain")
        return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)

    _Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    with open(path) as stream:
        yaml.load(stream, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    return True
