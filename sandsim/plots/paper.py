"""Figures of the sandsim study: analogues of Deshpande et al. (2009) Figs. 6-17.

Every function takes a collected dataset (``results/slug.nc`` from
:func:`sandsim.study.collect_slug`, ``results/charge.nc`` from
:func:`sandsim.study.collect_charge`) and returns a
:class:`matplotlib.figure.Figure`; nothing is shown or written, and pyplot's
global state is not touched.  Requested values that are not on the grid are
replaced by the nearest grid value, and the figure says which value it shows.

:data:`FIGURES` lists every figure with the dataset and charge shells it
needs; the workflow builds its targets from it, and :func:`make_figure`
draws one by name from the ``plots`` section of the workflow config.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..study import nearest

__all__ = [
    "FigureSpec",
    "FIGURES",
    "available_figures",
    "make_figure",
    "save_figure",
    "figure_profile_points",
    "slug_pressure_traces",
    "slug_impulse_ratio",
    "slug_profiles",
    "slug_impulse_map",
    "charge_fronts",
    "charge_traces",
    "charge_pavg_impulse",
    "charge_impulse_comparison",
    "bare_kingery_bulmash",
]

MPA = 1.0e6
US = 1.0e-6
MS = 1.0e-3
TNT_DENSITY = 1600.0  # kg m-3, §5 (used only when a dataset does not give its gauge radii)

_COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
_SHELL_STYLE = {
    "bare": dict(color="#555555", marker="s", label="bare charge"),
    "dry": dict(color="#D55E00", marker="o", label="dry sand"),
    "wet": dict(color="#0072B2", marker="^", label="wet sand"),
}


def _figure(nrows=1, ncols=1, width=None, height=3.6, **kwargs):
    from matplotlib.figure import Figure

    width = width or max(5.4, 4.6 * ncols)
    fig = Figure(figsize=(width, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kwargs)
    return fig, axes


def save_figure(fig, png, pdf=None, dpi=150):
    """Write ``fig`` as PNG (and PDF); returns the paths written."""
    written = []
    fig.savefig(png, dpi=dpi)
    written.append(png)
    if pdf is not None:
        # the PNG's draw placed the axes: keep them, so that the PDF does not run the layout again
        fig.set_layout_engine("none")
        fig.savefig(pdf)
        written.append(pdf)
    return written


def _unique_nearest(grid, requested):
    """Nearest grid value of each requested value, duplicates removed, order kept."""
    out = []
    for x in np.atleast_1d(requested):
        v = nearest(grid, x)
        if v not in out:
            out.append(v)
    return out


def _plain_log_ticks(axis):
    """Label a log axis with plain numbers (0.5, 2, 10) instead of 5x10^-1."""
    from matplotlib.ticker import FuncFormatter

    def major(y, _):
        return f"{y:g}"

    def minor(y, _):
        low, high = sorted(axis.get_view_interval())
        decades = math.log10(high / low) if low > 0 else 99
        mantissa = round(y / 10 ** math.floor(math.log10(y) + 1e-9), 6) if y > 0 else 0
        if decades < 0.7:
            keep = set(range(1, 10))
        elif decades < 1.5:
            keep = {2, 3, 5}
        elif decades < 2.5:
            keep = {2, 5}
        else:
            keep = set()
        return f"{y:g}" if mantissa in keep else ""

    axis.set_major_formatter(FuncFormatter(major))
    axis.set_minor_formatter(FuncFormatter(minor))


def _fmt(x):
    return f"{x:g}"


def _no_data(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


# ---------------------------------------------------------------------------
# slug (§4)
# ---------------------------------------------------------------------------


def _slug_point(ds, rho_init, e, v0):
    point = ds.sel(rho_init=rho_init, e=e, v0=v0)
    # the common time axis runs past this run's end (zero load there): draw the run's own record
    t = point["time"].values
    keep = t <= float(point["t_end"]) if "t_end" in point else np.ones(t.size, dtype=bool)
    return point, t[keep], point["p_target"].values[keep]


def _analytic_pulse(point):
    """App. C rectangular pulse (t, p) or None when undefined (rho_init = rho_crit)."""
    p_an = float(point["p_analytic"])
    t_an = float(point["t_pulse_analytic"])
    if not (math.isfinite(p_an) and math.isfinite(t_an) and t_an > 0):
        return None
    return np.array([0.0, 0.0, t_an, t_an]), np.array([0.0, p_an, p_an, 0.0])


def slug_pressure_traces(ds, rho_init=0.1, e=(0.9, 0.01), v0=(200, 500, 1000), analytic=True, title=None):
    """Target pressure p_target(t) for a few v0, one panel per e, with the App. C pulse (Figs. 6a, 9a).

    Parameters
    ----------
    ds : slug study dataset
    rho_init : initial relative density shown
    e : coefficients of restitution (one panel each)
    v0 : impact speeds (one line each)
    analytic : overlay the rectangular pulse of Eqs. C.3-C.4 (dashed, same colour)

    The traces are drawn as stored (impulse per output interval over the
    interval), without smoothing.
    """
    rho = nearest(ds["rho_init"].values, rho_init)
    e_values = _unique_nearest(ds["e"].values, e)
    v_values = sorted(_unique_nearest(ds["v0"].values, v0))
    fig, axes = _figure(1, len(e_values), sharey=True)
    for ax, ee in zip(axes[0], e_values):
        for color, v in zip(_COLORS, v_values):
            point, t, p = _slug_point(ds, rho, ee, v)
            ax.plot(t / US, p / MPA, color=color, lw=1.4, label=f"$v_0$ = {_fmt(v)} m/s")
            pulse = _analytic_pulse(point) if analytic else None
            if pulse is not None:
                ax.plot(pulse[0] / US, pulse[1] / MPA, color=color, lw=1.0, ls="--")
        ax.set_title(f"e = {_fmt(ee)}")
        ax.set_xlabel("time since impact, t [µs]")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("target pressure, $p_t$ [MPa]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if analytic:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color="k", ls="--", lw=1.0))
        labels.append("App. C (Eqs. C.3, C.4)")
    axes[0, -1].legend(handles, labels, fontsize=8, loc="upper right")
    fig.suptitle(title or f"Slug impact, $\\bar\\rho_{{init}}$ = {_fmt(rho)}: target pressure")
    return fig


def slug_impulse_ratio(ds, rho_init=(0.1, 0.6), title=None):
    """Transmitted over incoming impulse I_t/I_0 against v0, loose and dense slugs, every e (Fig. 6b)."""
    rho_values = sorted(_unique_nearest(ds["rho_init"].values, rho_init))
    fig, axes = _figure(1, 1, width=5.6, height=4.0)
    ax = axes[0, 0]
    styles = ("-", "--", ":", "-.")
    markers = ("o", "s", "^", "D", "v")
    v0 = ds["v0"].values
    for k, rho in enumerate(rho_values):
        for j, ee in enumerate(ds["e"].values):
            ratio = ds["I_ratio"].sel(rho_init=rho, e=ee).values
            ax.plot(v0, ratio, ls=styles[k % len(styles)], marker=markers[k % len(markers)], ms=4,
                    color=_COLORS[j % len(_COLORS)],
                    label=f"$\\bar\\rho_{{init}}$ = {_fmt(rho)}, e = {_fmt(ee)}")
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("impact speed, $v_0$ [m/s]")
    ax.set_ylabel("$I_t / I_0$ [-]")
    ax.set_ylim(bottom=min(0.9, float(np.nanmin(ds["I_ratio"].values)) - 0.05))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, ncol=2 if len(rho_values) * ds.sizes["e"] > 4 else 1)
    ax.set_title(title or "Momentum transmitted to the target")
    return fig


def _profile_index(ds, rho_init, e, v0):
    if "profile" not in ds.dims:
        return None
    hit = np.nonzero((ds["profile_rho_init"].values == rho_init) & (ds["profile_e"].values == e)
                     & (ds["profile_v0"].values == v0))[0]
    return int(hit[0]) if hit.size else None


def _snapshot_choice(times, t_stop, n):
    """n snapshot indices spread evenly in time over (0, t_stop]."""
    valid = np.nonzero(np.isfinite(times) & (times <= t_stop) & (times > 0))[0]
    if valid.size == 0:
        valid = np.nonzero(np.isfinite(times))[0]
    if valid.size <= n:
        return list(valid)
    targets = np.linspace(times[valid[0]], times[valid[-1]], n)
    chosen = []
    for target in targets:
        i = valid[np.argmin(np.abs(times[valid] - target))]
        if i not in chosen:
            chosen.append(i)
    return chosen


def slug_profiles(ds, variable="velocity", rho_init=0.1, e=(0.9, 0.01), v0=1000, n_snapshots=6, title=None):
    """Velocity (normalised by v0) or relative-density profiles along X/L at selected times (Figs. 7, 8, 9b).

    Snapshots are spread evenly in time up to 1.1 x the contact time; X is the
    undeformed distance from the impacted end, L the slug length.
    """
    rho = nearest(ds["rho_init"].values, rho_init)
    v = nearest(ds["v0"].values, v0)
    e_values = _unique_nearest(ds["e"].values, e)
    fig, axes = _figure(1, len(e_values), sharey=True)
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    for ax, ee in zip(axes[0], e_values):
        k = _profile_index(ds, rho, ee, v)
        if k is None:
            _no_data(ax, f"no profiles recorded for\nrho_init={_fmt(rho)}, e={_fmt(ee)}, v0={_fmt(v)}")
            continue
        prof = ds.isel(profile=k)
        times = prof["snapshot_time"].values
        t_stop = 1.1 * float(ds["t_contact_end"].sel(rho_init=rho, e=ee, v0=v))
        chosen = _snapshot_choice(times, t_stop, n_snapshots)
        X = prof["X"].values
        length = float(np.nanmax(X) + np.nanmin(X))  # centres at (i + 1/2) L / n
        for c, i in enumerate(chosen):
            y = prof[variable].values[i]
            if variable == "velocity":
                y = y / v
            color = cmap(c / max(len(chosen) - 1, 1))
            ax.plot(X / length, y, color=color, lw=1.3, label=f"t = {times[i] / US:.1f} µs")
        ax.set_title(f"e = {_fmt(ee)}")
        ax.set_xlabel("undeformed position from impacted end, X/L [-]")
        ax.set_xlim(0, 1)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="best")
    if variable == "velocity":
        axes[0, 0].set_ylabel("normalised particle velocity, $v/v_0$ [-]")
        what = "particle velocity"
    else:
        axes[0, 0].set_ylabel("relative density, $\\bar\\rho$ [-]")
        what = "relative density"
    fig.suptitle(title or f"Slug $\\bar\\rho_{{init}}$ = {_fmt(rho)}, $v_0$ = {_fmt(v)} m/s: {what}")
    return fig


def slug_impulse_map(ds, title=None):
    """I_t/I_0 over (v0, rho_init), one panel per e."""
    e_values = list(ds["e"].values)
    fig, axes = _figure(1, len(e_values), sharey=True, height=3.8)
    ratio = ds["I_ratio"]
    vmin, vmax = float(np.nanmin(ratio.values)), float(np.nanmax(ratio.values))
    if not vmax > vmin:
        vmax = vmin + 1e-6
    mesh = None
    for ax, ee in zip(axes[0], e_values):
        z = ratio.sel(e=ee).transpose("rho_init", "v0").values
        v0 = ds["v0"].values
        rho = ds["rho_init"].values
        mesh = ax.pcolormesh(v0, rho, z, shading="nearest", cmap="magma", vmin=vmin, vmax=vmax)
        if len(v0) > 1 and len(rho) > 1:
            from matplotlib.ticker import MaxNLocator

            levels = [lv for lv in MaxNLocator(6).tick_values(vmin, vmax) if vmin < lv < vmax]
            if levels:
                cs = ax.contour(v0, rho, z, levels=levels, colors="w", linewidths=0.7)
                ax.clabel(cs, fontsize=7, fmt="%.1f")
        ax.plot(*np.meshgrid(v0, rho), ls="none", marker=".", ms=2, color="0.8")
        ax.set_title(f"e = {_fmt(ee)}")
        ax.set_xlabel("impact speed, $v_0$ [m/s]")
    axes[0, 0].set_ylabel("initial relative density, $\\bar\\rho_{init}$ [-]")
    fig.colorbar(mesh, ax=list(axes[0]), label="$I_t / I_0$ [-]", shrink=0.9)
    fig.suptitle(title or "Impulse ratio map of the slug study")
    return fig


def figure_profile_points(grid, plot_config):
    """Grid points whose profiles the figures need: (rho_init, e, v0) tuples on the grid.

    ``grid`` maps ``rho_init``, ``e``, ``v0`` to lists of values; ``plot_config``
    is the workflow's ``plots`` section (defaults are used for missing keys).
    """
    cfg = dict(DEFAULT_PLOTS, **(plot_config or {}))
    pick = {k: (lambda x, k=k: nearest(grid[k], x)) for k in ("rho_init", "e", "v0")}
    points = []
    for ee in cfg["trace_e"]:
        points.append((pick["rho_init"](cfg["loose_rho_init"]), pick["e"](ee), pick["v0"](cfg["loose_profile_v0"])))
    points.append((pick["rho_init"](cfg["dense_rho_init"]), pick["e"](cfg["dense_e"]),
                   pick["v0"](cfg["dense_profile_v0"])))
    unique = []
    for p in points:
        if p not in unique:
            unique.append(p)
    return unique


# ---------------------------------------------------------------------------
# charges (§5)
# ---------------------------------------------------------------------------


def _shell(ds, shell):
    shells = [str(s) for s in ds["shell"].values]
    return ds.isel(shell=shells.index(shell)) if shell in shells else None


def _trace(sub, name, standoff=None):
    """(t, y) of one trace of one shell, up to the end of its run (the common time axis runs past it)."""
    t = sub["time"].values
    y = sub[name].sel(standoff=standoff).values if standoff is not None else sub[name].values
    ok = np.isfinite(t) & np.isfinite(y)
    if "t_end" in sub:
        ok &= t <= float(sub["t_end"])
    return t[ok], y[ok]


def charge_fronts(ds, shells=("dry", "wet"), title=None):
    """Radii of the gas, trailing-edge and leading-edge fronts against time, one panel per shell (Fig. 12)."""
    present = [s for s in shells if _shell(ds, s) is not None]
    fig, axes = _figure(1, max(len(present), 1), sharey=True)
    if not present:
        _no_data(axes[0, 0], f"none of the shells {list(shells)} in this study")
        return fig
    fronts = (("r_gas", "explosive gas", "k", "-"), ("r_trailing", "sand trailing edge", "#D55E00", "--"),
              ("r_leading", "sand leading edge", "#0072B2", "-"), ("r_shock", "air shock", "#009E73", ":"))
    for ax, shell in zip(axes[0], present):
        sub = _shell(ds, shell)
        for name, label, color, ls in fronts:
            if name in sub and np.any(np.isfinite(sub[name].values)):
                t, r = _trace(sub, name)
                ax.plot(t / MS, r, color=color, ls=ls, lw=1.4, label=label)
        radii = _gauge_radius(ds, shell)
        if radii is not None:
            for r in radii:
                ax.axhline(r, color="0.7", lw=0.6, ls=":")
        ax.set_title(f"{_SHELL_STYLE.get(shell, {}).get('label', shell)}")
        ax.set_xlabel("time since detonation, t [ms]")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    axes[0, 0].set_ylabel("radius from the charge centre, r [m]")
    fig.suptitle(title or "Fronts of the expanding shell (dotted: gauge radii)")
    return fig


def _pulse_window(sub, standoff, t, y):
    """Time limits around the pulse at one gauge (arrival/departure when known)."""
    ta = float(sub["t_arrival"].sel(standoff=standoff)) if "t_arrival" in sub else np.nan
    td = float(sub["t_departure"].sel(standoff=standoff)) if "t_departure" in sub else np.nan
    if not (math.isfinite(ta) and math.isfinite(td) and td > ta):
        if np.any(np.isfinite(y)) and np.nanmax(np.abs(y)) > 0:
            nz = np.nonzero(np.abs(y) > 1e-3 * np.nanmax(np.abs(y)))[0]
        else:
            nz = []
        if len(nz) == 0:
            return None
        ta, td = t[nz[0]], t[nz[-1]]
    pad = 0.25 * (td - ta) + 1e-6
    return max(0.0, ta - pad), td + pad


_VAR_LABEL = {
    "p_d": "stagnation pressure, $p_d$ [MPa]",
    "p_s": "static pressure, $p_s$ [MPa]",
}


def charge_traces(ds, shell, panels, kingery_bulmash=False, title=None):
    """Pressure traces at gauges of one shell (Figs. 13, 14, 16).

    Parameters
    ----------
    ds : charge study dataset
    shell : "bare", "dry" or "wet"
    panels : sequence of (variable, standoff) pairs, variable "p_d" or "p_s"
        (a list of variables for one panel draws them together)
    kingery_bulmash : mark the Kingery-Bulmash peak incident overpressure and
        arrival time of a free-air TNT burst at each gauge (bare charge)
    """
    sub = _shell(ds, shell)
    fig, axes = _figure(1, len(panels))
    if sub is None:
        _no_data(axes[0, 0], f"shell {shell!r} not in this study")
        return fig
    standoffs = ds["standoff"].values
    radii = _gauge_radius(ds, shell)
    for ax, (names, s_req) in zip(axes[0], panels):
        s = nearest(standoffs, s_req)
        names = [names] if isinstance(names, str) else list(names)
        window = None
        for j, name in enumerate(names):
            if name not in sub:
                continue
            t, y = _trace(sub, name, s)
            ax.plot(t / MS, y / MPA, lw=1.3, color=_COLORS[j], label=_VAR_LABEL.get(name, name).split(",")[0])
            w = _pulse_window(sub, s, t, y)
            if w is not None:
                window = w if window is None else (min(window[0], w[0]), max(window[1], w[1]))
        if kingery_bulmash and radii is not None:
            kb = _kb(ds, shell, radii)
            if kb is not None:
                k = int(np.argmin(np.abs(standoffs - s)))
                p_kb, t_kb = kb.peak_incident_overpressure[k], kb.arrival_time[k]
                if np.isfinite(p_kb):
                    ax.axhline(p_kb / MPA, color="k", ls="--", lw=0.9, label="Kingery-Bulmash $P_{so}$")
                if np.isfinite(t_kb):
                    ax.axvline(t_kb / MS, color="k", ls=":", lw=0.9, label="Kingery-Bulmash $t_a$")
                    if window is not None:
                        window = (min(window[0], 0.9 * t_kb / 1.0), window[1])
        if window is not None:
            ax.set_xlim(window[0] / MS, window[1] / MS)
        ax.set_title(f"s = {_fmt(s)} m")
        ax.set_xlabel("time since detonation, t [ms]")
        ylabel = _VAR_LABEL.get(names[0], names[0]) if len(names) == 1 else "pressure [MPa]"
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper right")
    label = _SHELL_STYLE.get(shell, {}).get("label", shell)
    fig.suptitle(title or f"{label}: pressure at the gauges")
    return fig


def charge_pavg_impulse(ds, shells=("dry", "wet"), title=None):
    """Average pressure p_avg (Eq. 5.6) and impulse I_s (Eq. 5.5) against stand-off (Fig. 15)."""
    fig, axes = _figure(1, 2)
    s = ds["standoff"].values
    for shell in shells:
        sub = _shell(ds, shell)
        if sub is None:
            continue
        st = _SHELL_STYLE.get(shell, dict(label=shell))
        if "p_avg" in sub:
            axes[0, 0].plot(s, sub["p_avg"].values / MPA, **st)
        if "I_s" in sub:
            axes[0, 1].plot(s, sub["I_s"].values / 1e3, **st)
    axes[0, 0].set_ylabel("average pressure, $p_{avg}$ [MPa]")
    axes[0, 1].set_ylabel("impulse, $I_s$ [kPa s]")
    for ax, tag in zip(axes[0], "ab"):
        ax.set_xlabel("stand-off, s [m]")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        ax.set_title(f"({tag})")
    fig.suptitle(title or "Sand-shell loads against stand-off")
    return fig


def charge_impulse_comparison(ds, shells=("bare", "dry", "wet"), title=None):
    """Impulse I_s against stand-off for every shell, log scale (Fig. 17)."""
    fig, axes = _figure(1, 1, width=5.2, height=4.0)
    ax = axes[0, 0]
    s = ds["standoff"].values
    drawn = False
    for shell in shells:
        sub = _shell(ds, shell)
        if sub is None or "I_s" not in sub:
            continue
        vals = sub["I_s"].values
        if np.any(np.isfinite(vals) & (vals > 0)):
            ax.plot(s, vals / 1e3, **_SHELL_STYLE.get(shell, dict(label=shell)))
            drawn = True
    if drawn:
        ax.set_yscale("log")
        _plain_log_ticks(ax.yaxis)
        ax.legend(fontsize=8)
    ax.set_xlabel("stand-off, s [m]")
    ax.set_ylabel("impulse, $I_s$ [kPa s]")
    ax.grid(alpha=0.3, which="both")
    ax.set_title(title or "Impulse of bare and sand-encased charges")
    return fig


def _scalar(ds, shell, name):
    """A per-shell value stored as a variable on ``shell`` or as a global attribute."""
    sub = _shell(ds, shell)
    if sub is not None and name in sub and sub[name].ndim == 0:
        return float(sub[name])
    if name in ds.attrs:
        try:
            return float(ds.attrs[name])
        except (TypeError, ValueError):
            return None
    return None


def _gauge_radius(ds, shell):
    """Gauge radii from the charge centre [m]: the dataset's own, or r_charge + h + s.

    Uses ``gauge_radius`` (or ``r_gauge``) when the dataset has it (sandsim.run_charge
    does); otherwise the charge radius (``charge_radius``, or from ``charge_mass`` and
    the TNT density ``charge_density``, default 1600 kg m-3) plus ``shell_thickness``
    (the bare scene keeps it too, to place its gauges like the shells') plus the stand-off.
    """
    sub = _shell(ds, shell)
    if sub is None:
        return None
    for name in ("gauge_radius", "r_gauge"):
        if name in sub:
            return np.asarray(sub[name].values, dtype=float)
    mass = _scalar(ds, shell, "charge_mass")
    if mass is None:
        return None
    density = _scalar(ds, shell, "charge_density") or TNT_DENSITY
    radius = _scalar(ds, shell, "charge_radius") or (3.0 * mass / (4.0 * math.pi * density)) ** (1.0 / 3.0)
    thickness = _scalar(ds, shell, "shell_thickness")
    return radius + (thickness or 0.0) + ds["standoff"].values


def _kb(ds, shell, radii):
    from ..reference.kingery_bulmash import kingery_bulmash

    mass = _scalar(ds, shell, "charge_mass")
    if mass is None:
        return None
    return kingery_bulmash(np.asarray(radii, dtype=float), mass)


def bare_kingery_bulmash(ds, title=None):
    """Bare charge against Kingery-Bulmash (1984): peak overpressure, impulse and arrival vs stand-off."""
    fig, axes = _figure(1, 3, width=12.6)
    sub = _shell(ds, "bare")
    if sub is None:
        _no_data(axes[0, 0], "no bare charge in this study")
        return fig
    s = ds["standoff"].values
    radii = _gauge_radius(ds, "bare")
    kb = _kb(ds, "bare", radii) if radii is not None else None
    rows = (("p_so_peak", "peak_incident_overpressure", MPA, "peak side-on overpressure [MPa]", True),
            ("i_so", "incident_impulse", 1.0, "side-on impulse, $i_{so}$ [Pa s]", True),
            ("t_so_arrival", "arrival_time", MS, "shock arrival time, $t_a$ [ms]", False))
    s_fine = np.linspace(0.8 * s.min(), 1.1 * s.max(), 200)
    kb_fine = _kb(ds, "bare", radii[0] - s[0] + s_fine) if kb is not None else None
    for ax, (name, kb_name, scale, label, log) in zip(axes[0], rows):
        if name in sub:
            ax.plot(s, sub[name].values / scale, marker="s", color="#555555", label="sandsim (ideal-gas charge)")
        if kb is not None:
            ax.plot(s_fine, np.asarray(getattr(kb_fine, kb_name)) / scale, ls="--", color="k",
                    label="Kingery-Bulmash (1984)")
            ax.plot(s, np.asarray(getattr(kb, kb_name)) / scale, ls="none", color="k", marker="x")
        ax.set_xlabel("stand-off, s [m]")
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
            _plain_log_ticks(ax.yaxis)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    mass = _scalar(ds, "bare", "charge_mass")
    fig.suptitle(title or ("Bare charge in air against Kingery-Bulmash"
                           + (f" (W = {mass:g} kg TNT)" if mass else "")))
    return fig


# ---------------------------------------------------------------------------
# the registry
# ---------------------------------------------------------------------------

DEFAULT_PLOTS = dict(
    loose_rho_init=0.1, dense_rho_init=0.6, trace_e=[0.9, 0.01], loose_trace_v0=[200, 500, 1000],
    dense_trace_v0=[500, 1000], dense_e=0.01, loose_profile_v0=1000, dense_profile_v0=500, n_snapshots=6,
    trace_standoffs=[0.1, 0.9], dpi=150,
)


@dataclass(frozen=True)
class FigureSpec:
    """One figure: its name (file stem), dataset, the shells it needs and how it is drawn."""

    name: str
    dataset: str  # "slug" or "charge"
    draw: Callable  # (dataset, plot config) -> Figure
    description: str
    shells: tuple = field(default=())  # charge: at least one of these must be in the study


def _s_lo_hi(cfg):
    s = list(cfg["trace_standoffs"])
    return s[0], s[-1]


FIGURES = {
    spec.name: spec
    for spec in (
        FigureSpec("fig06a_loose_pressure", "slug",
                   lambda ds, c: slug_pressure_traces(ds, c["loose_rho_init"], c["trace_e"], c["loose_trace_v0"]),
                   "Loose-slug target pressure for three v0, e = 0.9 and 0.01, with the App. C pulse"),
        FigureSpec("fig06b_impulse_ratio", "slug",
                   lambda ds, c: slug_impulse_ratio(ds, (c["loose_rho_init"], c["dense_rho_init"])),
                   "I_t/I_0 against v0 for loose and dense slugs"),
        FigureSpec("fig07_loose_velocity", "slug",
                   lambda ds, c: slug_profiles(ds, "velocity", c["loose_rho_init"], c["trace_e"],
                                               c["loose_profile_v0"], c["n_snapshots"]),
                   "Loose-slug velocity profiles at v0 = 1000 m/s, e = 0.9 and 0.01"),
        FigureSpec("fig08_loose_density", "slug",
                   lambda ds, c: slug_profiles(ds, "rel_density", c["loose_rho_init"], c["trace_e"],
                                               c["loose_profile_v0"], c["n_snapshots"]),
                   "Loose-slug relative-density profiles at v0 = 1000 m/s, e = 0.9 and 0.01"),
        FigureSpec("fig09a_dense_pressure", "slug",
                   lambda ds, c: slug_pressure_traces(ds, c["dense_rho_init"], [c["dense_e"]], c["dense_trace_v0"]),
                   "Dense-slug target pressure with the App. C pulse"),
        FigureSpec("fig09b_dense_velocity", "slug",
                   lambda ds, c: slug_profiles(ds, "velocity", c["dense_rho_init"], [c["dense_e"]],
                                               c["dense_profile_v0"], c["n_snapshots"]),
                   "Dense-slug velocity profiles at v0 = 500 m/s"),
        FigureSpec("impulse_map", "slug", lambda ds, c: slug_impulse_map(ds),
                   "I_t/I_0 over (v0, rho_init), one panel per e"),
        FigureSpec("fig12_fronts", "charge", lambda ds, c: charge_fronts(ds),
                   "Gas, trailing and leading fronts of the dry and wet shells", ("dry", "wet")),
        FigureSpec("fig13_wet_pressure", "charge",
                   lambda ds, c: charge_traces(ds, "wet", [("p_d", _s_lo_hi(c)[0]), ("p_s", _s_lo_hi(c)[0]),
                                                          ("p_d", _s_lo_hi(c)[1])]),
                   "Wet sand: p_d and p_s at the nearest gauge, p_d at the farthest", ("wet",)),
        FigureSpec("fig14_dry_pressure", "charge",
                   lambda ds, c: charge_traces(ds, "dry", [("p_d", _s_lo_hi(c)[0]), ("p_d", _s_lo_hi(c)[1])]),
                   "Dry sand: p_d at the nearest and farthest gauges", ("dry",)),
        FigureSpec("fig15_pavg_impulse", "charge", lambda ds, c: charge_pavg_impulse(ds),
                   "p_avg and I_s against stand-off, dry and wet", ("dry", "wet")),
        FigureSpec("fig16_bare_pressure", "charge",
                   lambda ds, c: charge_traces(ds, "bare", [(("p_d", "p_s"), _s_lo_hi(c)[0]),
                                                           (("p_d", "p_s"), _s_lo_hi(c)[1])],
                                               kingery_bulmash=True),
                   "Bare charge: p_d and p_s with the Kingery-Bulmash peak and arrival", ("bare",)),
        FigureSpec("bare_kingery_bulmash", "charge", lambda ds, c: bare_kingery_bulmash(ds),
                   "Bare charge peak overpressure, impulse and arrival against Kingery-Bulmash", ("bare",)),
        FigureSpec("fig17_impulse_shells", "charge", lambda ds, c: charge_impulse_comparison(ds),
                   "I_s against stand-off for the bare, dry and wet charges", ("bare", "dry", "wet")),
    )
}


def available_figures(dataset, shells=()):
    """Names of the figures of ``dataset`` ("slug" or "charge") that the study can draw."""
    shells = set(shells)
    return [spec.name for spec in FIGURES.values()
            if spec.dataset == dataset and (not spec.shells or shells.intersection(spec.shells))]


def make_figure(name, ds, plot_config=None):
    """Draw the registered figure ``name`` from ``ds`` with the workflow's ``plots`` settings."""
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; known: {sorted(FIGURES)}")
    cfg = dict(DEFAULT_PLOTS, **(plot_config or {}))
    if FIGURES[name].dataset == "charge":
        # a sweep of engineering inputs adds dims: the figures draw its first case
        from ..study.grids import CHARGE_SWEEP_KEYS

        ds = ds.isel({key: 0 for key in CHARGE_SWEEP_KEYS if key in ds.dims})
    return FIGURES[name].draw(ds, cfg)
