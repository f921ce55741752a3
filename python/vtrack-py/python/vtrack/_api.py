"""The documented functions of the package: each converts its arguments, calls the Rust
workflow of the extension (``vtrack._vtrack``) and shapes the answer as dicts and pandas
DataFrames. No workflow logic lives here: columns, ranges and rule names come from Rust."""

from __future__ import annotations

import json as _json
import os as _os
from pathlib import Path as _Path
from typing import Any as _Any, Dict as _Dict, Mapping as _Mapping, Optional as _Optional, \
    Union as _Union

import numpy as _np
import pandas as _pd

from . import _vtrack

__version__ = _vtrack.__version__

_Source = _Union[str, _Mapping[str, _Any], _os.PathLike]


def presets() -> _Dict[str, str]:
    """The built-in cases: name -> description."""
    return dict(_vtrack.presets())


def config(preset: str = "zygiene2015") -> _Dict[str, _Any]:
    """A preset's complete configuration as a plain dict (the TOML structure, SI units)."""
    return _json.loads(_vtrack.validate(preset))


def validate(config_or_preset: _Source = "zygiene2015",
             set: _Optional[_Mapping[str, _Any]] = None) -> _Dict[str, _Any]:
    """The validated, complete configuration; raises ConfigError naming every bad field."""
    return _json.loads(_vtrack.validate(_source(config_or_preset), dict(set or {})))


def _source(s: _Source):
    """A dict as it is, a path as text: the extension tells presets, files and dicts apart."""
    return dict(s) if isinstance(s, _Mapping) else _os.fspath(s)


class Run:
    """A finished run: ``summary`` (dict, summary.json), ``timeseries`` and ``pad_forces``
    (DataFrames, units in the column names), ``sleepers``, ``impacts``, ``losses``
    (DataFrames from the summary), and ``save(dir)``."""

    def __init__(self, handle: "_vtrack.RunHandle"):
        self._h = handle
        self.summary: _Dict[str, _Any] = _json.loads(handle.summary_json())
        self._series: _Optional[_pd.DataFrame] = None
        self._pads: _Optional[_pd.DataFrame] = None

    @property
    def timeseries(self) -> _pd.DataFrame:
        """One row per output time: time_s, wheel_position_m, contact_force_n, z1_m, ..."""
        if self._series is None:
            names, rows, data = self._h.timeseries()
            a = _np.frombuffer(data, dtype="<f8").reshape(rows, len(names))
            self._series = _pd.DataFrame(a, columns=names)
            for c in ("contact_points", "newton_iterations"):
                self._series[c] = self._series[c].astype("int32")
        return self._series

    @property
    def pad_forces(self) -> _pd.DataFrame:
        """Force through each pad into its sleeper, N: time_s, sleeper_0_n, sleeper_1_n, ...;
        with a travelling window (``track.window``) time_s, first_sleeper, seat_0_n, ... where
        seat K is track sleeper first_sleeper + K of that row (as in pad_forces.csv)."""
        if self._pads is None:
            times, n, data, first = self._h.pad_forces()
            t = _np.frombuffer(times, dtype="<f8")
            f = _np.frombuffer(data, dtype="<f8").reshape(len(t), n)
            first = _np.frombuffer(first, dtype="<f8")
            if len(first):
                df = _pd.DataFrame(f, columns=[f"seat_{j}_n" for j in range(n)])
                df.insert(0, "first_sleeper", first.astype("int64"))
            else:
                df = _pd.DataFrame(f, columns=[f"sleeper_{j}_n" for j in range(n)])
            df.insert(0, "time_s", t)
            self._pads = df
        return self._pads

    @property
    def sleepers(self) -> _pd.DataFrame:
        """Static and peak pad force and peak ballast force of every sleeper."""
        return _pd.DataFrame(self.summary["sleepers"])

    @property
    def impacts(self) -> _pd.DataFrame:
        """Every impact: time, position, peak force, nearest sleeper, bay fraction."""
        return _pd.DataFrame(self.summary["impacts"])

    @property
    def losses(self) -> _pd.DataFrame:
        """Every contact loss: start, end, duration, wheel position, causing flat."""
        return _pd.DataFrame(self.summary["contact_losses"])

    def save(self, dir: _Union[str, _os.PathLike], format: str = "csv") -> list:
        """Writes the files `vtrack run` writes (tables in csv | parquet | both, plots,
        report.html, the detector zones' wayside.csv, the rail profile, summary.json last);
        returns their names."""
        return self._h.save(_Path(dir), format)

    def __repr__(self) -> str:
        s = self.summary
        return (f"<vtrack.Run peak {s['peak_contact_force_n'] / 1e3:.2f} kN, "
                f"{s['contact_loss_count']} losses, {s['steps']} steps>")


def run(config_or_preset: _Source = "zygiene2015",
        set: _Optional[_Mapping[str, _Any]] = None, outputs: str = "full",
        label: _Optional[str] = None) -> Run:
    """Runs a case: a preset name, a configuration dict or a TOML file, with ``set``
    overrides by dotted path (``{"vehicle.speed_kmh": 60, "wheel.defects[0].length": 0.06}``;
    numpy numbers and arrays are taken as they are). ``outputs="summary"`` keeps no tables.
    Releases the GIL; Ctrl-C stops the run and raises KeyboardInterrupt. Raises ConfigError
    (``.fields``) or DivergedError."""
    return Run(_vtrack.run(_source(config_or_preset), dict(set or {}), outputs, label))


def sweep_presets() -> list:
    """Names of the built-in sweeps."""
    return [name for name, _ in _vtrack.sweep_presets()]


def sweep(definition: _Source, jobs: _Optional[int] = None,
          out: _Union[str, _os.PathLike] = "vtrack-sweep", lockstep: int = 4) -> _pd.DataFrame:
    """Runs a sweep (preset name, TOML file or text, or a dict with an ``axis`` list) into
    ``out`` as `vtrack sweep` does — resumable, each case committed as it ends, ``lockstep``
    cases stepped together on each thread (1: one at a time; the same results), the table,
    plots and report at the end — and returns the cases table."""
    text, base = _vtrack.sweep_definition(_source(definition))
    _vtrack.sweep_run(text, base, _Path(out), jobs or _os.cpu_count() or 1, lockstep=lockstep)
    return _pd.read_csv(_Path(out) / "cases.csv")


def kam(speed_kmh, flat_length_mm, radius_m=0.495, load_kn=100.0, depth_mm=None,
        psi_rad=0.0, calibration: _Optional[_Union[str, _os.PathLike]] = None,
        extrapolate: bool = False, relation: str = "chord") -> _pd.DataFrame:
    """KAM, the closed-form peak impact force of a flat (MODEL.md §9), for one case or arrays
    of cases (numpy broadcasting): one row per case with the peak force above static
    ``f_max_n``, the curve's ``xi_c``, ``n1``, ``n2``, ``l0_m``, ``duration_s`` and
    ``in_domain``. ``depth_mm`` defaults to the depth by ``relation`` (chord: a new flat).
    Each case is checked as ``vtrack kam predict`` checks one (a flat shorter than the
    radius, no deeper than its chord). ``calibration`` is a TOML file written by
    ``vtrack kam fit`` (default: the shipped one). Cases outside the calibrated domain raise
    ConfigError naming it, unless ``extrapolate``."""
    depth = _np.nan if depth_mm is None else depth_mm
    cols = _np.broadcast_arrays(*(_np.atleast_1d(_np.asarray(x, dtype=float)) for x in
                                  (speed_kmh, flat_length_mm, depth, radius_m, load_kn,
                                   psi_rad)))
    cases = _np.stack([c.ravel() for c in cols], axis=1).tolist()
    names, rows, domain = _vtrack.kam(cases, relation,
                                      None if calibration is None else _Path(calibration),
                                      extrapolate)
    out = _pd.DataFrame(rows, columns=names)
    out["in_domain"] = out["in_domain"].astype(bool)
    out.attrs["domain"] = domain
    return out


def size_flats(records, columns: str = "", relation: str = "chord", radius_m: float = 0.46,
               load_kn: float = 100.0, track_uncertainty: float = 0.10,
               measurement_uncertainty: float = 0.05,
               model_uncertainty: _Optional[float] = None,
               rules: str = "fra,trafikverket,ratio3",
               table: _Optional[_Union[str, _os.PathLike]] = None,
               calibration: _Optional[_Union[str, _os.PathLike]] = None) -> _pd.DataFrame:
    """Wayside detector records assessed, row for row as ``vtrack wayside size`` does (the
    same reader, mapping, units and checks): the flat length (interval
    ``flat_length_lo_mm`` … ``flat_length_hi_mm``, best ``flat_length_mm``) that explains
    each peak, by KAM or by a full-model sweep ``table`` (its folder or ``cases.csv``) where
    it covers the record (``sized_by``); the alarm rules triggered (``alarms``); the workshop
    limits on the sized and on measured flats.

    ``records`` is a DataFrame (or a CSV path) in the records schema (README, "Wayside");
    ``columns`` maps fields to its columns with units, ``"speed=V:mph,peak=F:kips"``. A bad
    row keeps its place with ``status = "bad row"`` and the reason in ``error``. ``rules``
    names built-in sets and TOML files, comma-separated. The returned frame is ``records``
    with the result columns of sized.csv appended; ``attrs["sized_by"]`` says what sized
    them."""
    df = records if isinstance(records, _pd.DataFrame) else \
        _pd.read_csv(records, sep=None, engine="python", comment="#")
    csv = df.to_csv(index=False).encode()
    names, nums, texts, errors, about = _vtrack.size_flats(
        csv, columns, relation, radius_m, load_kn, track_uncertainty,
        measurement_uncertainty, model_uncertainty, rules,
        None if table is None else _Path(table),
        None if calibration is None else _Path(calibration))
    out = df.copy()
    got = dict(nums)
    got.update(texts)
    for name in names:
        out[name] = got[name]
    out["error"] = errors
    out.attrs["sized_by"] = about
    return out
