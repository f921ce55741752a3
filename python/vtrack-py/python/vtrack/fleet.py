"""The fleet, wheel by wheel, from Python: ``vtrack.fleet`` is ``vtrack wayside ingest |
wheels | wheel | stations`` (the same Rust workflow, the same SQLite store, the same columns).

>>> import vtrack.fleet as fleet
>>> fleet.ingest(["records.csv"], "fleet.sqlite", events="events.csv")
>>> worst = fleet.wheels("fleet.sqlite").head(20)        # ranked by P(length > 63.5 mm)
>>> w = fleet.wheel("fleet.sqlite", worst.wheel[0])
>>> w.estimate.plot(x="time", y="flat_length_mm")
>>> fleet.stations("fleet.sqlite").factors

Every estimate is a posterior from all of a wheel's passages (README, "The fleet"):
``p_flat``, the length at its last passage with a 90 % interval, ``p_cfr_215_103f`` (the
probability that it is longer than 49 CFR 215.103(f)'s 63.5 mm), ``p_limit`` (a limit of your
own), ``p_growing``, the depth, the passages and stations used.
"""

from __future__ import annotations

import io as _io
import os as _os
from dataclasses import dataclass as _dataclass
from pathlib import Path as _Path
from typing import List as _List, Optional as _Optional, Sequence as _Sequence, \
    Union as _Union

import pandas as _pd

from . import _vtrack

__all__ = ["ingest", "wheels", "wheel", "stations", "Ingest", "Wheel", "Stations"]

_PathLike = _Union[str, _os.PathLike]


def _frame(text: str, texts: _Sequence[str] = ()) -> _pd.DataFrame:
    """A CSV of the workflow as a frame; ``texts`` are text columns (an empty cell is "")."""
    return _pd.read_csv(_io.StringIO(text), keep_default_na=True,
                        converters={c: str for c in texts})


def _opt(p: _Optional[_PathLike]) -> _Optional[_Path]:
    return None if p is None else _Path(p)


@_dataclass
class Ingest:
    """What an ingest did: the report as ``vtrack wayside ingest`` prints it, and per file
    its rows, the passages added, those already in the store and the bad rows."""
    report: str
    files: _pd.DataFrame

    def __str__(self) -> str:
        return self.report


def ingest(files: _Union[_PathLike, _Sequence[_PathLike]], db: _PathLike,
           events: _Optional[_PathLike] = None, columns: str = "", strict: bool = False,
           radius_m: float = 0.46, load_kn: float = 100.0, axles: int = 4,
           estimate: bool = True, table: _Optional[_PathLike] = None,
           calibration: _Optional[_PathLike] = None, window_days: float = 90.0,
           coverage: float = 0.75, noise: float = 0.02,
           method_error: _Optional[float] = None, limit_mm: float = 63.5,
           reference_station: _Optional[str] = None, error_band_kmh: float = 20.0,
           relation: str = "chord") -> Ingest:
    """Records files (CSV or Parquet, the records schema; ``columns`` maps other names and
    units) into the store ``db`` in one transaction — the same file twice or overlapping
    files never duplicate a passage, bad rows are reported and kept out, an error or a kill
    leaves the store as it was — then every wheel's estimate (unless ``estimate=False``).
    ``events`` is a CSV ``wheel,time,event`` (reprofiled or replaced) that starts a wheel's
    history anew; ``table`` a full-model sweep (folder or cases.csv) the estimate takes the
    force from where it covers a passage (KAM elsewhere); passages within ``error_band_kmh``
    of speed share the method's error; ``relation`` (chord or rounded) gives the depth."""
    if isinstance(files, (str, _os.PathLike)):
        files = [files]
    report, per = _vtrack.fleet_ingest(
        [_Path(f) for f in files], _Path(db), _opt(events), columns, strict, radius_m,
        load_kn, axles, estimate, _opt(table), _opt(calibration), window_days, coverage,
        noise, method_error, limit_mm, reference_station, error_band_kmh, relation)
    return Ingest(report, _pd.DataFrame(per, columns=["file", "rows", "added", "repeated",
                                                      "bad"]))


def wheels(db: _PathLike, order: str = "p_cfr", station: _Optional[str] = None,
           vehicle: _Optional[str] = None, rule: _Optional[str] = None,
           min_p_flat: float = 0.0, limit: int = 100_000, offset: int = 0) -> _pd.DataFrame:
    """The wheels of the store's last estimate, ranked (``order``: p_cfr, p_limit, p_flat,
    median or last_seen; ties longest flat first), filtered by a station they passed, a
    vehicle, an alarm of a rule set (fra, trafikverket, ratio3) or a least P(flat); the
    columns of ``wheels.csv``. ``attrs["total"]`` is how many match in all."""
    text, total = _vtrack.fleet_wheels(_Path(db), order, station, vehicle, rule, min_p_flat,
                                       limit, offset)
    df = _frame(text)
    df["alarms"] = df["alarms"].fillna("").astype(str)
    df.attrs["total"] = total
    return df


@_dataclass
class Wheel:
    """One wheel: its passages, its estimate after each of them (the last row is now), and
    the summary ``vtrack wayside wheel`` prints."""
    wheel: str
    summary: str
    passages: _pd.DataFrame
    estimate: _pd.DataFrame

    def __str__(self) -> str:
        return self.summary


def wheel(db: _PathLike, wheel: str, table: _Optional[_PathLike] = None,
          calibration: _Optional[_PathLike] = None, window_days: float = 90.0,
          coverage: float = 0.75, noise: float = 0.02,
          method_error: _Optional[float] = None, limit_mm: float = 63.5,
          error_band_kmh: float = 20.0, relation: str = "chord") -> Wheel:
    """One wheel of the store (its id, or ``VEHICLE:AXLE:SIDE`` as seen from the A end),
    estimated with the store's fitted station factors and prior, after each passage of its
    current history; ``passages["use"]`` says which passages it used and why it left the
    others out."""
    summary, passages, estimate = _vtrack.fleet_wheel(
        _Path(db), wheel, _opt(table), _opt(calibration), window_days, coverage, noise,
        method_error, limit_mm, error_band_kmh, relation)
    return Wheel(wheel, summary, _frame(passages), _frame(estimate))


@_dataclass
class Stations:
    """The stations: their factors with 90 % intervals and drift alarms (``factors``), and
    the daily drift watch (``days``)."""
    factors: _pd.DataFrame
    days: _pd.DataFrame


def stations(db: _PathLike) -> Stations:
    """The stations of the store's last estimate (``stations.csv`` and ``station_days.csv``
    of ``vtrack wayside stations --out``)."""
    factors, days = _vtrack.fleet_stations(_Path(db))
    return Stations(_frame(factors, texts=("drift", "drift_start", "drift_flagged")),
                    _frame(days))
