"""The Python package against the CLI: the same summary bit for bit, the same columns, the
same errors, the same sweep table on a Dask LocalCluster, and resuming without recomputing."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import vtrack
from conftest import ROOT, cli

# The reference case at a coarse time step (the whole 0.56 s, five impacts).
COARSE = {"simulation.time_step": 1e-5, "contact.points": 401}


def test_the_reference_run_equals_the_cli_bit_for_bit(tmp_path, vtrack_bin):
    r = vtrack.run("zygiene2015", set=COARSE)
    args = [f"--set={k}={v}" for k, v in COARSE.items()]
    cli(vtrack_bin, "run", "--preset", "zygiene2015", "--out", "o", "-q", *args, cwd=tmp_path)
    want = json.loads((tmp_path / "o/summary.json").read_text())
    got = dict(r.summary)
    for s in (want, got):
        s.pop("wall_time_s")
        s.pop("preset")
    assert got == want
    # One flat impact per wheel revolution: five in 0.56 s (MODEL.md §10).
    assert r.summary["contact_loss_count"] == 5
    # A DataFrame column equals the CSV column (ten significant digits in the CSV).
    csv = pd.read_csv(tmp_path / "o/timeseries.csv")
    assert list(csv.columns) == list(r.timeseries.columns)
    np.testing.assert_allclose(r.timeseries["contact_force_n"], csv["contact_force_n"], rtol=1e-9, atol=1e-6)
    assert r.timeseries["contact_points"].dtype == np.int32
    pads = pd.read_csv(tmp_path / "o/pad_forces.csv")
    np.testing.assert_allclose(r.pad_forces.to_numpy(), pads.to_numpy(), rtol=1e-9, atol=1e-6)
    assert len(r.impacts) == 5 and len(r.losses) == 5 and len(r.sleepers) == 41


def test_a_travelling_window_run_equals_the_cli_and_names_its_seats(tmp_path, vtrack_bin):
    win = {**COARSE, "simulation.duration": 0.2, "track.window.bays": 24}
    r = vtrack.run("zygiene2015", set=win)
    args = [f"--set={k}={v}" for k, v in win.items()]
    cli(vtrack_bin, "run", "--preset", "zygiene2015", "--out", "w", "-q", *args, cwd=tmp_path)
    want = json.loads((tmp_path / "w/summary.json").read_text())
    assert r.summary["window"] == want["window"] and want["window"]["shifts"] > 0
    assert r.summary["peak_contact_force_n"] == want["peak_contact_force_n"]
    pads = pd.read_csv(tmp_path / "w/pad_forces.csv")
    assert list(pads.columns[:3]) == ["time_s", "first_sleeper", "seat_0_n"]
    assert list(r.pad_forces.columns) == list(pads.columns)
    np.testing.assert_allclose(r.pad_forces.to_numpy(), pads.to_numpy(), rtol=1e-9, atol=1e-6)
    # The window moves on: its first sleeper grows along the run.
    assert pads["first_sleeper"].iloc[-1] > pads["first_sleeper"].iloc[0]


def test_save_writes_the_files_of_the_cli(tmp_path):
    r = vtrack.run("zygiene2015", set={**COARSE, "simulation.duration": 0.06})
    names = r.save(tmp_path / "py", format="both")
    for n in ["summary.json", "timeseries.csv", "timeseries.parquet", "pad_forces.csv", "config.toml", "sleepers.csv"]:
        assert n in names and (tmp_path / "py" / n).exists()
    back = pd.read_parquet(tmp_path / "py/timeseries.parquet")
    assert back["contact_force_n"].max() == r.timeseries["contact_force_n"].max()


def test_a_bad_field_raises_config_error_naming_it():
    with pytest.raises(vtrack.ConfigError) as e:
        vtrack.run("zygiene2015", set={"vehicle.speed_kmh": -10, "track.pad_stiffness": 0})
    fields = {f["path"]: f for f in e.value.fields}
    assert fields["vehicle.speed_kmh"]["allowed"] == "[0, 500]"
    assert fields["vehicle.speed_kmh"]["unit"] == "km/h"
    assert "track.pad_stiffness" in fields
    with pytest.raises(vtrack.ConfigError, match="sped_kmh"):
        vtrack.validate("zygiene2015", set={"vehicle.sped_kmh": 1})
    with pytest.raises(vtrack.ConfigError, match="a number in"):
        vtrack.run({"vehicle": {"speed_kmh": "fast"}})


def test_a_diverging_run_raises_diverged_error_with_time_and_hint():
    with pytest.raises(vtrack.DivergedError, match="Hint"):
        vtrack.run("zygiene2015", set={**COARSE, "simulation.duration": 0.01,
                                       "simulation.newton_tolerance": 1e-300,
                                       "simulation.max_newton_iterations": 3})


def test_config_is_a_plain_dict_that_runs_back():
    c = vtrack.config("zygiene2015")
    assert c["vehicle"]["speed_kmh"] == 100.0
    c["vehicle"]["speed_kmh"] = 60.0
    c["simulation"].update(duration=0.02, time_step=1e-5)
    r = vtrack.run(c, outputs="summary")
    assert r.summary["steps"] == 2000
    assert vtrack.validate(c)["vehicle"]["speed_kmh"] == 60.0


# Outputs that depend on how the cases ran (wall time, steps shared in lockstep), not on them.
BOOKKEEPING = ["wall_time_s", "lockstep_steps"]


def _table(path: Path) -> pd.DataFrame:
    return pd.read_csv(path).drop(columns=BOOKKEEPING)


def test_a_dask_local_cluster_sweep_equals_the_cli_sweep(tmp_path, vtrack_bin):
    distributed = pytest.importorskip("distributed")
    import vtrack.dask

    cli(vtrack_bin, "sweep", "--preset", "smoke", "--out", "cli", "--jobs", "2", cwd=tmp_path)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster, \
            distributed.Client(cluster) as client:
        table = vtrack.dask.sweep("smoke", client, out=tmp_path / "dask", batch=1)
    assert len(table) == 4 and (table["status"] == "ok").all()
    pd.testing.assert_frame_equal(_table(tmp_path / "dask/cases.csv"), _table(tmp_path / "cli/cases.csv"))
    # vtrack.sweep (threads, no Dask) gives the same table.
    t = vtrack.sweep("smoke", jobs=2, out=tmp_path / "py")
    pd.testing.assert_frame_equal(t.drop(columns=BOOKKEEPING), _table(tmp_path / "cli/cases.csv"))
    # One case at a time: the same table; lockstep 0 is refused.
    t1 = vtrack.sweep("smoke", jobs=1, out=tmp_path / "py1", lockstep=1)
    assert (t1["lockstep_steps"] == 0).all() and (t["lockstep_steps"] > 0).any()
    pd.testing.assert_frame_equal(t1.drop(columns=BOOKKEEPING), t.drop(columns=BOOKKEEPING))
    with pytest.raises(ValueError, match="lockstep = 0"):
        vtrack.sweep("smoke", out=tmp_path / "py0", lockstep=0)


KILL_SWEEP = """
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401"]
[[axis]]
key = "vehicle.speed_kmh"
values = [40, 80, 120]
[[axis]]
key = "flat.length_mm"
values = [40, 60, 80, 100]
"""

DRIVER = """
import sys, distributed, vtrack.dask
cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                   dashboard_address=None)
client = distributed.Client(cluster)
vtrack.dask.sweep(open(sys.argv[1]).read(), client, out=sys.argv[2], batch=1)
"""


def test_a_killed_dask_sweep_resumes_without_recomputing_a_finished_case(tmp_path):
    pytest.importorskip("distributed")
    (tmp_path / "s.toml").write_text(KILL_SWEEP)
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-c", DRIVER, str(tmp_path / "s.toml"), str(out)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    def committed():
        d = out / "cases"
        return sorted(f for f in d.glob("*.json")) if d.exists() else []
    while len(committed()) < 3:
        assert time.time() - t0 < 300 and p.poll() is None, "no case committed"
        time.sleep(0.02)
    p.send_signal(signal.SIGKILL)
    p.wait()
    before = {f.name: f.stat().st_mtime_ns for f in committed()}
    assert 3 <= len(before) < 12
    import distributed
    import vtrack.dask
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        table = vtrack.dask.sweep(KILL_SWEEP, client, out=out, batch=1)
    assert len(table) == 12 and (table["status"] == "ok").all()
    for name, mtime in before.items():
        assert (out / "cases" / name).stat().st_mtime_ns == mtime, f"{name} was recomputed"


def test_the_examples_run(tmp_path):
    env = dict(os.environ, VTRACK_EXAMPLE_OUT=str(tmp_path), VTRACK_EXAMPLE_QUICK="1")
    for ex in sorted((ROOT / "examples").glob("*.py")):
        out = subprocess.run([sys.executable, str(ex)], env=env, capture_output=True, text=True, cwd=tmp_path)
        assert out.returncode == 0, f"{ex.name}: {out.stderr}"


INTERRUPTED = """
import signal, time, vtrack
# Python's own Ctrl-C handler, whatever this process inherited (a shell's background job
# starts with SIGINT ignored, and Python then keeps ignoring it).
signal.signal(signal.SIGINT, signal.default_int_handler)
print("started", flush=True)
t0 = time.time()
try:
    vtrack.run("zygiene2015")          # the full reference run: tens of seconds
except KeyboardInterrupt:
    print("interrupted after", round(time.time() - t0, 1), "s")
"""


def test_ctrl_c_interrupts_a_run_cleanly():
    p = subprocess.Popen([sys.executable, "-c", INTERRUPTED], stdout=subprocess.PIPE, text=True)
    # The signal once the run has begun.
    assert p.stdout.readline() == "started\n"
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    # The run looks for a pending signal every 4096 steps: a fraction of a second.
    assert p.returncode == 0 and out.startswith("interrupted after"), out


def test_kam_equals_the_cli_and_refuses_outside_its_domain(tmp_path, vtrack_bin):
    # One case through the CLI and the same through Python: the same shipped calibration.
    out = subprocess.run([vtrack_bin, "kam", "predict", "--speed-kmh", "80",
                          "--flat-length-mm", "60", "--radius-m", "0.46", "--load-kn", "90",
                          "--out", str(tmp_path / "k")], capture_output=True, text=True,
                         check=True).stdout
    cli = float(out.split("F_max")[1].split("kN")[0])
    k = vtrack.kam(80, 60, radius_m=0.46, load_kn=90)
    assert abs(k.f_max_n[0] / 1e3 - cli) < 0.051
    # Arrays broadcast, one row per case; larger flats strike harder.
    many = vtrack.kam(80, [30, 60, 90], radius_m=0.46, load_kn=90)
    assert list(many.flat_length_mm) == [30, 60, 90]
    assert many.f_max_n.is_monotonic_increasing
    with pytest.raises(ValueError, match="outside the calibrated domain"):
        vtrack.kam(200, 60)
    assert not vtrack.kam(200, 60, extrapolate=True).in_domain[0]


RECORDS = """station,train,axle,speed_kmh,peak_kn,static_kn,flat_length_mm,flat2_length_mm
S1,T1,1,52,310,100,,
S1,T1,2,52,140,100,,
S1,T1,3,52,101,100,,
S1,T2,1,80,420,110,80,
S1,T2,2,x,300,100,,
S1,T2,3,90,260,100,60,55
S1,T3,1,40,150,90,30,
S1,T3,2,70,90,100,,
S1,T3,3,110,230,95,50,
"""


def test_size_flats_equals_the_cli_row_for_row(tmp_path, vtrack_bin):
    (tmp_path / "r.csv").write_text(RECORDS)
    subprocess.run([vtrack_bin, "wayside", "size", "r.csv", "--out", "o"], cwd=tmp_path,
                   capture_output=True, text=True, check=True)
    cli_rows = pd.read_csv(tmp_path / "o" / "sized.csv")
    df = pd.read_csv(tmp_path / "r.csv")
    got = vtrack.size_flats(df)
    assert len(got) == len(df), "a bad row keeps its place"
    bad = got[got.status == "bad row"]
    assert list(bad.index) == [4, 7]
    assert "not a number" in bad.error[4] or "missing" in bad.error[4]
    assert "below the static force" in bad.error[7]
    good = got[got.status != "bad row"].reset_index(drop=True)
    assert list(good.status) == list(cli_rows.status)
    for c in ["flat_length_lo_mm", "flat_length_mm", "flat_length_hi_mm", "flat_depth_mm"]:
        a, b = good[c].to_numpy(), cli_rows[c].to_numpy()
        same = (np.isnan(a) & np.isnan(b)) | (np.abs(a - b) < 0.006)  # the CLI prints 0.01 mm
        assert same.all(), (c, a, b)
    assert list(good.alarms.fillna("")) == list(cli_rows.alarms.fillna(""))
    # Both cases of 49 CFR 215.103(f) on the measured flats: 80 mm alone, 60 + 55 adjoining.
    assert got.measured_cfr_215_103f[3] == "exceeded: a flat longer than 2.5 in"
    assert got.measured_cfr_215_103f[5] == "exceeded: two adjoining flats longer than 2 in"
    assert got.measured_cfr_215_103f[6] == "within"
    assert "KAM" in got.attrs["sized_by"]
    # Units through the same mapping as the CLI: mph and kips give the same sizes.
    k = pd.DataFrame({"V": df.speed_kmh.iloc[[0, 3]].astype(float) / 1.609344,
                      "F": df.peak_kn.iloc[[0, 3]] / 4.4482216152605,
                      "P": df.static_kn.iloc[[0, 3]] / 4.4482216152605})
    kk = vtrack.size_flats(k, columns="speed=V:mph,peak=F:kips,static=P:kips")
    assert abs(kk.flat_length_mm.iloc[0] - got.flat_length_mm.iloc[0]) < 1e-9
    with pytest.raises(ValueError, match="no column 'speed_kmh'"):
        vtrack.size_flats(pd.DataFrame({"v": [1.0]}))
    with pytest.raises(ValueError, match="unknown unit"):
        vtrack.size_flats(df, columns="peak=peak_kn:lb")


def _files(d: Path) -> set:
    return {str(p.relative_to(d)) for p in d.rglob("*") if p.is_file()}


def test_run_save_writes_the_same_folder_as_vtrack_run(tmp_path, vtrack_bin):
    # A short run with measuring zones and a rail profile: every kind of file a run writes.
    sets = {**COARSE, "simulation.duration": 0.05,
            "rail_geometry.dips": [{"start": 9.0, "length": 0.5, "depth": 0.0005}],
            "wayside.zones": [{"type": "shear", "start": 9.5, "length": 0.3},
                              {"type": "seat", "sleeper": 18}]}
    r = vtrack.run("zygiene2015", set=sets)
    r.save(tmp_path / "py", format="both")
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(vtrack._vtrack.config_toml("zygiene2015", "test", sets))
    cli(vtrack_bin, "run", str(cfg), "--out", "cli", "-q", "--format", "both", cwd=tmp_path)
    py, cl = _files(tmp_path / "py"), _files(tmp_path / "cli")
    assert py == cl, (py ^ cl)
    for name in ["wayside.csv", "rail_profile.csv", "plots/rail_profile.svg", "report.html"]:
        assert name in py
    for name in sorted(n for n in py if n.endswith(".csv")):
        a, b = pd.read_csv(tmp_path / "py" / name), pd.read_csv(tmp_path / "cli" / name)
        pd.testing.assert_frame_equal(a, b, obj=name)
    for name in ["timeseries.parquet", "pad_forces.parquet"]:
        pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "py" / name),
                                      pd.read_parquet(tmp_path / "cli" / name), obj=name)
    want = json.loads((tmp_path / "cli/summary.json").read_text())
    got = json.loads((tmp_path / "py/summary.json").read_text())
    for s in (want, got):
        s.pop("wall_time_s")
        s.pop("preset")
    assert got == want


def test_the_package_exports_what_it_documents_and_errors_print_their_names():
    public = {n for n in dir(vtrack) if not n.startswith("_")}
    # Submodules (imported by other tests) are not names of the package itself.
    assert public - {"dask", "fleet"} == set(vtrack.__all__), public ^ set(vtrack.__all__)
    assert vtrack.ConfigError.__name__ == "ConfigError"
    assert repr(vtrack.ConfigError("x")) == "ConfigError('x')"
    assert issubclass(vtrack.ConfigError, ValueError) and issubclass(vtrack.ConfigError, vtrack.VtrackError)


def test_nan_and_numpy_values_reach_the_field_checks():
    # NaN or an infinity is refused by its field, named, not by a JSON bridge.
    for bad in (float("nan"), float("inf")):
        with pytest.raises(vtrack.ConfigError) as e:
            vtrack.validate("zygiene2015", set={"vehicle.speed_kmh": bad})
        assert [f["path"] for f in e.value.fields] == ["vehicle.speed_kmh"]
    with pytest.raises(vtrack.ConfigError, match="vehicle.speed_kmh"):
        c = vtrack.config()
        c["vehicle"]["speed_kmh"] = float("nan")
        vtrack.validate(c)
    # numpy scalars from arange/linspace are numbers like any other.
    for v in (np.int64(60), np.float32(60.0), np.linspace(60, 80, 2)[0]):
        assert vtrack.validate("zygiene2015", set={"vehicle.speed_kmh": v})["vehicle"]["speed_kmh"] == 60.0


def test_kam_checks_the_geometry_as_the_cli_does():
    # A 60 mm flat cannot be 100 mm deep, nor a flat longer than the wheel radius.
    with pytest.raises(vtrack.ConfigError, match="deeper than the chord"):
        vtrack.kam(60, 60, depth_mm=100)
    with pytest.raises(vtrack.ConfigError, match="shorter than the radius"):
        vtrack.kam(60, 600, radius_m=0.46)


BAD_VALUES = [float("nan"), float("inf"), -float("inf"), -1, 0, 1e308, "x", None, [], {},
              np.int64(3), np.float32(2.5), np.array([1.0, 2.0])]


def _only_clean_errors(f):
    """Runs f: a result, or one of the errors a bad input should give — never a panic."""
    try:
        f()
    except (vtrack.VtrackError, ValueError, TypeError, OSError):
        pass


def test_generated_bad_inputs_through_the_api_never_panic():
    # Every configuration field of the reference case, every bad value.
    fields = []
    def walk(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            elif not isinstance(v, list):
                fields.append(prefix + k)
    walk(vtrack.config(), "")
    assert len(fields) > 50
    for field in fields:
        for bad in BAD_VALUES[:8]:
            _only_clean_errors(lambda: vtrack.validate("zygiene2015", set={field: bad}))
    # The other entries with bad arguments.
    for bad in BAD_VALUES:
        _only_clean_errors(lambda: vtrack.kam(bad, 60))
        _only_clean_errors(lambda: vtrack.kam(80, bad, radius_m=bad))
        _only_clean_errors(lambda: vtrack.size_flats(pd.DataFrame({"speed_kmh": [bad], "peak_kn": [300.0]})))
        _only_clean_errors(lambda: vtrack.size_flats(pd.DataFrame({"speed_kmh": [60.0], "peak_kn": [300.0]}), radius_m=bad))
        _only_clean_errors(lambda: vtrack.run("zygiene2015", set={"simulation.duration": bad}, outputs="summary"))


def test_a_huge_sweep_and_a_one_row_table_are_errors_not_an_abort(tmp_path):
    # Hardening 2, P1: an axis of 10^12 values (the process aborted) is refused at once.
    with pytest.raises(ValueError, match="at most 1000000 cases"):
        vtrack.sweep({"preset": "zygiene2015", "axis": [{"key": "vehicle.speed_kmh", "from": 60,
                                                          "to": 100, "count": 10**12}]},
                     jobs=1, out=tmp_path / "p1")
    # P2: a sizing table with one length at its speed (a panic) is a ConfigError.
    (tmp_path / "t.csv").write_text(
        "case_index,status,speed_kmh,wheel_radius_m,static_wheel_load_n,flat_length_m,flat_depth_m,"
        "impact_force_above_static_n,impact_bay_fraction\n0,ok,60,0.46,100000,0.06,0.000978,150000,0.5\n")
    with pytest.raises(vtrack.ConfigError, match="no speed with at least 3 flat lengths"):
        vtrack.size_flats(pd.DataFrame({"speed_kmh": [60.0], "peak_kn": [300.0], "static_kn": [100.0],
                                        "wheel_diameter_mm": [920.0]}), table=tmp_path / "t.csv")
