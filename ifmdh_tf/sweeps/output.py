"""The result of a sweep as an :class:`xarray.Dataset` with units and provenance, and netCDF.

One dimension per grid key; variables ``n_e_rpm`` ... ``T_sh_Nm`` (the data-file
outputs, ``steady``), ``K_s_paper``, ``K_s_secant``, ``K_s_local`` (N·m/rpm, output
side), ``pole_re``/``pole_im`` (rad/s, dimension ``pole``), ``K_s_dynamic_abs``/
``K_s_dynamic_phase_deg`` (N·m/rpm, degree, dimension ``omega`` [rad/s]; ``_cl_`` for
the closed loop), the margins and ``reason``; units in
each variable's ``units`` attribute; the configuration, the parameter set and the
toolbox version in the global attributes.  Used by :func:`ifmdh_tf.sweeps.sweep.run_sweep`.
"""

from __future__ import annotations

import json

import numpy as np

from ..errors import ParameterError
from ..physics import model
from .config import DYNAMIC, INPUTS, MARGINS, SweepConfig, jsonable

__all__ = ["dataset", "write_netcdf", "netcdf_engine", "sweep_summary"]

_N_POLES = len(model.STATE_NAMES)
_UNITS = {"rpm": "rpm", "MPa": "MPa", "Lmin": "L/min", "Nm": "N·m"}
_LONG = {
    "n_e_rpm": "e-motor speed", "n_p_rpm": "pump speed", "n_m_rpm": "hydraulic-motor speed",
    "n_T_rpm": "load speed", "p_MPa": "system pressure", "q_p_Lmin": "pump outlet flow",
    "q_m_Lmin": "motor inlet flow", "T_e_Nm": "e-motor torque", "T_sh_Nm": "pump shaft torque",
}  # fmt: skip


def netcdf_engine() -> str:
    """netCDF4 when importable, else h5netcdf (which needs h5py)."""
    for engine, module in (("netcdf4", "netCDF4"), ("h5netcdf", "h5py")):
        try:
            __import__(module)
        except ImportError:
            continue
        return engine
    raise ParameterError("writing netCDF needs the netCDF4 package (or h5netcdf with h5py)")


def write_netcdf(ds, path):
    """Write ``ds`` to ``path`` with :func:`netcdf_engine`."""
    from ..support.fileio import atomic_path

    engine = netcdf_engine()
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine=engine)


def dataset(cfg: SweepConfig, arrays, reason, engine, limits=None):
    """The Dataset of a finished sweep: ``arrays`` (name -> (combination, plane[, pole])),
    ``reason`` (combination, plane), ``engine`` the description of where it ran."""
    import xarray as xr

    from .._version import __version__
    from ..parameters import presets
    from ..parameters.params import field_info

    axes = cfg.param_axes
    inputs = [k for k in INPUTS if k in cfg.grid]
    internal = list(axes) + inputs  # storage order: parameter axes, then f_s, T_l
    shape_int = tuple(len(cfg.grid[k]) for k in internal)
    order = [internal.index(k) for k in cfg.dims]

    def shaped(a, extra=()):
        a = a.reshape(shape_int + extra)
        return np.transpose(a, order + list(range(len(shape_int), len(shape_int) + len(extra))))

    data = {}
    for name, a in arrays.items():
        if name.startswith("pole"):
            part = "real" if name == "pole_re" else "imaginary"
            data[name] = (cfg.dims + ("pole",), shaped(a, (_N_POLES,)),
                          {"units": "rad/s", "long_name": f"{part} part of the linearised "
                           "plant's poles, sorted by magnitude"})  # fmt: skip
        elif name in DYNAMIC:
            unit, long = DYNAMIC[name]
            data[name] = (cfg.dims + ("omega",), shaped(a, (len(cfg.omega),)),
                          {"units": unit, "long_name": long + ", output side"})  # fmt: skip
        elif name in MARGINS:
            unit, long = MARGINS[name]
            data[name] = (cfg.dims, shaped(a), {"units": unit, "long_name": long})
        elif name.startswith("K_s_"):
            d = name[4:]
            long = f"speed stiffness, definition '{d}', output side (docs/model.md)"
            data[name] = (cfg.dims, shaped(a), {"units": "N·m/rpm", "long_name": long})
        else:
            unit = _UNITS[name.rsplit("_", 1)[1]]
            data[name] = (cfg.dims, shaped(a), {"units": unit, "long_name": _LONG[name]})
    data["reason"] = (cfg.dims, shaped(np.asarray(reason, dtype=object)),
                      {"long_name": "empty, or why the point has no values (NaN)"})  # fmt: skip
    if limits is None:
        limits = np.full(np.shape(reason), "", dtype=object)
    long_lim = (
        "empty inside the operating envelope, else the excursions (comma-separated: "
        "[limits] keys, stalled, reversed, negative_pressure; ifmdh_tf.analysis.envelope)"
    )
    data["limits"] = (cfg.dims, shaped(np.asarray(limits, dtype=object)), {"long_name": long_lim})
    coords: dict[str, tuple] = {}
    for k in cfg.dims:
        unit = {"f_s": "Hz", "T_l": "N·m"}.get(k) or field_info(k)["unit"]
        long = {"f_s": "supply frequency", "T_l": "load torque"}.get(k) or field_info(k)["doc"]
        coords[k] = (k, cfg.grid[k], {"units": unit, "long_name": long})
    if "poles" in cfg.compute:
        coords["pole"] = ("pole", np.arange(_N_POLES))
    if "stiffness.dynamic" in cfg.compute:
        coords["omega"] = ("omega", np.asarray(cfg.omega, float),
                           {"units": "rad/s", "long_name": "angular frequency of the dynamic "
                            "stiffness"})  # fmt: skip
    n_bad = int(np.sum(np.asarray(reason, dtype=str) != ""))
    prov = ""
    if cfg.params_source in presets.NAMES:
        prov = json.dumps(
            {k: v["source"] for k, v in presets.provenance(cfg.params_source).items()}
        )
    import datetime as _dt

    attrs = {
        "title": "ifmdh_tf sweep",
        "description": cfg.description,
        "ifmdh_tf_version": __version__,
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "engine": engine,
        "config": cfg.text,
        "config_sha256": cfg.fingerprint(),
        "params_source": cfg.params_source,
        "params_name": cfg.params.name,
        "params_json": json.dumps(jsonable(cfg.params.to_dict()), sort_keys=True),
        "params_effects": ", ".join(cfg.params.effect_names),
        "params_provenance": prov,
        "fixed_json": json.dumps(cfg.fixed, sort_keys=True),
        "compute": ", ".join(cfg.compute),
        "stiffness_side": "output",
        "stiffness_notes": (
            "K_s_paper: Eqs. (20)-(22) as printed; K_s_secant: T_l/(w_0 - w_T) with the no-load "
            "speed at the same f_s, its T_l -> 0 limit (the local value) where |T_l| < 1e-6 N·m; "
            "K_s_local: -dT_l/dw_T (implicit-function theorem); K_s_dynamic_*: -1/G(jw), G the "
            "linearised T_l -> n_T transfer function (open loop; _cl_ closed through the "
            "configuration's controller), magnitude and phase per omega. N·m/rpm."
        ),
        "failed_points": n_bad,
        "envelope_points": int(np.sum(np.asarray(limits, dtype=str) != "")),
        "Conventions": "units in each variable's 'units' attribute; SI parameters",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def sweep_summary(ds, max_lines: int = 10) -> list[str]:
    """Lines naming the failed points (with their reason) and the envelope's excursions.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.sweeps.sweep import parse_config, run_sweep, sweep_summary
    >>> ds = run_sweep(parse_config({"params": "paper", "compute": ["steady"],
    ...                 "grid": {"f_s": [30.0], "T_l": [100.0, 330.0]}}), progress=False)
    >>> sweep_summary(ds)
    ['outside the operating envelope: 1 point (P_max 1); see the limits variable']
    """
    reason = ds["reason"].stack(point=ds["reason"].dims) if ds["reason"].ndim else ds["reason"]
    lines = []
    bad = [(i, str(r)) for i, r in enumerate(np.ravel(reason.values)) if str(r)]
    for i, r in bad[:max_lines]:
        where = ", ".join(f"{k} = {_plain(v)}" for k, v in _point_coords(reason, i).items())
        lines.append(f"failed point {where}: {r}")
    if len(bad) > max_lines:
        lines.append(f"... and {len(bad) - max_lines} more failed points (see the reason variable)")
    kinds: dict = {}
    lim = [str(v) for v in np.ravel(ds["limits"].values)] if "limits" in ds else []
    for v in lim:
        for k in filter(None, v.split(",")):
            kinds[k] = kinds.get(k, 0) + 1
    n_out = sum(1 for v in lim if v)
    if n_out:
        what = ", ".join(f"{k} {n}" for k, n in kinds.items())
        lines.append(f"outside the operating envelope: {n_out} point{'s' if n_out > 1 else ''} "
                     f"({what}); see the limits variable")  # fmt: skip
    return lines


def _plain(v):
    v = v.item() if hasattr(v, "item") else v
    return f"{v:g}" if isinstance(v, float) else str(v)


def _point_coords(stacked, i) -> dict:
    if "point" not in stacked.dims:
        return {}
    idx = stacked["point"].values[i]
    names = stacked.indexes["point"].names
    return dict(zip(names, idx if isinstance(idx, tuple) else (idx,), strict=True))
