"""vtrack: vertical impact of a damaged railway wheel on an uneven, discretely supported track.

The full model of the `vtrack` command line, from Python: the same configuration (a plain
dict of the TOML structure, overrides by dotted path), the same run entry, the same sweep
engine and the same files. SI units everywhere; a name says the unit where it is not SI
(``speed_kmh``).

>>> import vtrack
>>> run = vtrack.run("zygiene2015", set={"simulation.time_step": 1e-5})
>>> run.summary["peak_contact_force_n"]              # N
>>> run.timeseries.plot(x="time_s", y="contact_force_n")
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Union

import numpy as np
import pandas as pd

from . import _vtrack
from ._vtrack import ConfigError, DivergedError, VtrackError

__version__ = _vtrack.__version__
__all__ = [
    "ConfigError",
    "DivergedError",
    "VtrackError",
    "Run",
    "config",
    "kam",
    "presets",
    "run",
    "size_flats",
    "sweep",
    "sweep_presets",
    "validate",
]

Config = Dict[str, Any]


def presets() -> Dict[str, str]:
    """The built-in cases: name -> description."""
    return dict(_vtrack.presets())


def config(preset: str = "zygiene2015") -> Config:
    """A preset's complete configuration as a plain dict (the TOML structure, SI units)."""
    return json.loads(_vtrack.preset_json(preset))


def _base(config_or_preset: Union[str, Mapping[str, Any], os.PathLike]) -> tuple:
    """(config JSON, folder of its side files) from a preset name, a dict or a TOML file."""
    if isinstance(config_or_preset, Mapping):
        return json.dumps(dict(config_or_preset)), "."
    p = Path(config_or_preset)
    if p.suffix == ".toml" and p.exists():
        import tomllib  # Python 3.11+; older: pip install tomli

        with open(p, "rb") as f:
            data = tomllib.load(f)
        return json.dumps(data), str(p.parent)
    return _vtrack.preset_json(str(config_or_preset)), "."


def _sets(set: Optional[Mapping[str, Any]]) -> str:
    return json.dumps([[k, v] for k, v in (set or {}).items()])


def validate(config_or_preset: Union[str, Mapping[str, Any]] = "zygiene2015",
             set: Optional[Mapping[str, Any]] = None) -> Config:
    """The validated, complete configuration; raises ConfigError naming every bad field."""
    cfg, base = _base(config_or_preset)
    return json.loads(_vtrack.validate_json(cfg, _sets(set), base))


class Run:
    """A finished run: ``summary`` (dict, summary.json), ``timeseries`` and ``pad_forces``
    (DataFrames, units in the column names), ``sleepers``, ``impacts``, ``losses``
    (DataFrames from the summary), and ``save(dir)``."""

    def __init__(self, handle: "_vtrack.RunHandle"):
        self._h = handle
        self.summary: Dict[str, Any] = json.loads(handle.summary_json())
        self._series: Optional[pd.DataFrame] = None
        self._pads: Optional[pd.DataFrame] = None

    @property
    def timeseries(self) -> pd.DataFrame:
        """One row per output time: time_s, wheel_position_m, contact_force_n, z1_m, ..."""
        if self._series is None:
            names, rows, data = self._h.timeseries()
            a = np.frombuffer(data, dtype="<f8").reshape(rows, len(names))
            self._series = pd.DataFrame(a, columns=names)
            for c in ("contact_points", "newton_iterations"):
                self._series[c] = self._series[c].astype("int32")
        return self._series

    @property
    def pad_forces(self) -> pd.DataFrame:
        """Force through each pad into its sleeper, N: time_s, sleeper_0_n, sleeper_1_n, ..."""
        if self._pads is None:
            times, n, data = self._h.pad_forces()
            t = np.frombuffer(times, dtype="<f8")
            f = np.frombuffer(data, dtype="<f8").reshape(len(t), n)
            df = pd.DataFrame(f, columns=[f"sleeper_{j}_n" for j in range(n)])
            df.insert(0, "time_s", t)
            self._pads = df
        return self._pads

    @property
    def sleepers(self) -> pd.DataFrame:
        """Static and peak pad force and peak ballast force of every sleeper."""
        return pd.DataFrame(self.summary["sleepers"])

    @property
    def impacts(self) -> pd.DataFrame:
        """Every impact: time, position, peak force, nearest sleeper, bay fraction."""
        return pd.DataFrame(self.summary["impacts"])

    @property
    def losses(self) -> pd.DataFrame:
        """Every contact loss: start, end, duration, wheel position, causing flat."""
        return pd.DataFrame(self.summary["contact_losses"])

    def save(self, dir: Union[str, os.PathLike], format: str = "csv") -> list:
        """Writes the data files `vtrack run` writes (csv | parquet | both); `vtrack plot DIR`
        draws the plots and report from them."""
        return self._h.save(Path(dir), format)

    def __repr__(self) -> str:
        s = self.summary
        return (f"<vtrack.Run peak {s['peak_contact_force_n'] / 1e3:.2f} kN, "
                f"{s['contact_loss_count']} losses, {s['steps']} steps>")


def run(config_or_preset: Union[str, Mapping[str, Any]] = "zygiene2015",
        set: Optional[Mapping[str, Any]] = None, outputs: str = "full",
        label: Optional[str] = None) -> Run:
    """Runs a case: a preset name, a configuration dict or a TOML file, with ``set``
    overrides by dotted path (``{"vehicle.speed_kmh": 60, "wheel.defects[0].length": 0.06}``).
    ``outputs="summary"`` keeps no tables. Releases the GIL; Ctrl-C stops the run and raises
    KeyboardInterrupt. Raises ConfigError (``.fields``) or DivergedError."""
    cfg, base = _base(config_or_preset)
    if label is None and isinstance(config_or_preset, str) and not set:
        label = config_or_preset
    return Run(_vtrack.run(cfg, _sets(set), base, outputs, label))


def sweep_presets() -> list:
    """Names of the built-in sweeps (fig-s43, fig-s44, load-speed, impact-position, smoke)."""
    return ["fig-s43", "fig-s44", "load-speed", "impact-position", "smoke"]


def _definition(definition: Union[str, Mapping[str, Any], os.PathLike]) -> tuple:
    """(TOML text, base folder) of a sweep: a preset name, a TOML file, TOML text or a dict."""
    if isinstance(definition, Mapping):
        return _to_toml(definition), "."
    text = str(definition)
    p = Path(text)
    if "\n" not in text and p.suffix == ".toml" and p.exists():
        return p.read_text(), str(p.parent)
    if "\n" not in text and "=" not in text:
        return _vtrack.sweep_preset(text), "."
    return text, "."


def _to_toml(d: Mapping[str, Any]) -> str:
    """A sweep dict as TOML (scalars, lists and the list of [[axis]] tables)."""
    def val(v: Any) -> str:
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(float(v)) if isinstance(v, float) else str(v)

    lines = [f"{k} = {val(v)}" for k, v in d.items() if k not in ("axis", "axes")]
    for a in d.get("axis", d.get("axes", [])):
        lines.append("[[axis]]")
        lines += [f"{k} = {val(v)}" for k, v in a.items()]
    return "\n".join(lines) + "\n"


def sweep(definition: Union[str, Mapping[str, Any], os.PathLike], jobs: Optional[int] = None,
          out: Union[str, os.PathLike] = "vtrack-sweep", lockstep: int = 4) -> pd.DataFrame:
    """Runs a sweep (preset name, TOML file or text, or a dict with an ``axis`` list) into
    ``out`` as `vtrack sweep` does — resumable, each case committed as it ends, ``lockstep``
    cases stepped together on each thread (1: one at a time; the same results) — and returns
    the cases table (the CLI's cases.parquet)."""
    text, base = _definition(definition)
    _vtrack.sweep_run(text, base, Path(out), jobs or os.cpu_count() or 1, lockstep=lockstep)
    return pd.read_csv(Path(out) / "cases.csv")


def kam(speed_kmh, flat_length_mm, radius_m=0.495, load_kn=100.0, depth_mm=None,
        psi_rad=0.0, calibration: Optional[Union[str, os.PathLike]] = None,
        extrapolate: bool = False) -> pd.DataFrame:
    """KAM, the closed-form peak impact force of a flat (MODEL.md §9), for one case or arrays
    of cases (numpy broadcasting): one row per case with the peak force above static
    ``f_max_n``, the curve's ``xi_c``, ``n1``, ``n2``, ``l0_m``, ``duration_s`` and
    ``in_domain``. ``depth_mm`` defaults to the chord depth of a new flat. ``calibration`` is a
    TOML file written by ``vtrack kam fit`` (default: the shipped one). Cases outside the
    calibrated domain raise ValueError naming it, unless ``extrapolate``.
    """
    v, l, r, w, p = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, dtype=float))
                                          for x in (speed_kmh, flat_length_mm, radius_m,
                                                    load_kn, psi_rad)))
    length = l * 1e-3
    h = length / (2.0 * r)
    chord = r * h * h / (1.0 + np.sqrt(np.clip(1.0 - h * h, 0.0, None)))
    depth = chord if depth_mm is None else np.broadcast_to(
        np.asarray(depth_mm, dtype=float) * 1e-3, v.shape)
    cal = None if calibration is None else Path(calibration).read_text()
    rows, inside, domain = _vtrack.kam_batch(
        (v / 3.6).tolist(), length.tolist(), np.asarray(depth).tolist(), r.tolist(),
        (w * 1e3).tolist(), p.tolist(), cal)
    inside = np.array(inside, dtype=bool)
    if not extrapolate and not inside.all():
        bad = int((~inside).sum())
        raise ValueError(f"{bad} of {inside.size} cases lie outside the calibrated domain "
                         f"({domain}); pass extrapolate=True to predict anyway")
    out = pd.DataFrame(rows, columns=["f_max_n", "xi_c", "n1", "n2", "l0_m", "duration_s"])
    out.insert(0, "speed_kmh", v)
    out.insert(1, "flat_length_mm", l)
    out.insert(2, "depth_mm", np.asarray(depth) * 1e3)
    out.insert(3, "radius_m", r)
    out.insert(4, "load_kn", w)
    out["in_domain"] = inside
    out.attrs["domain"] = domain
    return out


_WAYSIDE_TEXT = ["status", "sized_by", "cfr_215_103f", "rule_1520_depth",
                 "measured_cfr_215_103f", "measured_1520_depth", "alarms", "error"]
_WAYSIDE_NUM = ["static_kn", "dynamic_kn", "flat_length_lo_mm", "flat_length_mm",
                "flat_length_hi_mm", "flat_depth_mm"]


def size_flats(records, columns: str = "", relation: str = "chord", radius_m: float = 0.46,
               load_kn: float = 100.0, track_uncertainty: float = 0.10,
               measurement_uncertainty: float = 0.05,
               model_uncertainty: Optional[float] = None,
               rules: str = "fra,trafikverket,ratio3",
               table: Optional[Union[str, os.PathLike]] = None,
               calibration: Optional[Union[str, os.PathLike]] = None) -> pd.DataFrame:
    """Wayside detector records assessed, row for row as ``vtrack wayside size`` does: the
    flat length (interval ``flat_length_lo_mm`` … ``flat_length_hi_mm``, best
    ``flat_length_mm``) that explains each peak, by KAM or by a full-model sweep ``table``
    (its folder or ``cases.csv``) where it covers the record (``sized_by``); the alarm rules
    triggered (``alarms``); the workshop limits on the sized and on measured flats.

    ``records`` is a DataFrame (or a CSV path) in the records schema (README, "Wayside");
    ``columns`` maps fields to its columns with units, ``"speed=V:mph,peak=F:kips"``. A bad
    row keeps its place with ``status = "bad row"`` and the reason in ``error``. ``rules``
    names built-in sets and TOML files, comma-separated. The returned frame is ``records``
    with the result columns appended; ``attrs["sized_by"]`` says what sized them.
    """
    df = pd.read_csv(records, sep=None, engine="python", comment="#") \
        if not isinstance(records, pd.DataFrame) else records
    numeric, texts = _vtrack.wayside_fields(columns)
    nums = []
    for field, column, factor, required in numeric:
        if column not in df.columns:
            if required:
                raise ValueError(f"no column '{column}' for the required field {field} "
                                 f"(columns: {', '.join(map(str, df.columns))}); map it with "
                                 f"columns='{field}=COLUMN[:UNIT]'")
            nums.append([float("nan")] * len(df))
            continue
        x = pd.to_numeric(df[column], errors="coerce").to_numpy(dtype=float)
        nums.append((x * factor).tolist())
    txt = [df[c].astype(str).where(df[c].notna(), "").tolist() if c in df.columns else []
           for _, c in texts]
    names, tomls = [], []
    for item in (r.strip() for r in rules.split(",")):
        if item.endswith(".toml"):
            tomls.append((item, Path(item).read_text()))
        elif item:
            names.append(item)
    tab = None
    if table is not None:
        t = Path(table)
        t = t / "cases.csv" if t.is_dir() else t
        tab = (str(t), t.read_text())
    cal = None if calibration is None else Path(calibration).read_text()
    tx, nx, about = _vtrack.wayside_size(
        nums, txt, relation, radius_m, load_kn * 1e3, track_uncertainty,
        measurement_uncertainty, model_uncertainty, names, tomls, cal, tab)
    out = df.copy()
    for name, col in zip(_WAYSIDE_NUM, nx):
        out[name] = col
    for name, col in zip(_WAYSIDE_TEXT, tx):
        out[name] = col
    out.attrs["sized_by"] = about
    return out
