"""vtrack.fleet: the fleet's store and estimates from Python, the same as the CLI's."""
from pathlib import Path

import pandas as pd
import pytest

import vtrack
import vtrack.fleet as fleet
from conftest import ROOT, cli

TABLES = ROOT / "crates/vtrack-app/tests/data/fleet"


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory, vtrack_bin):
    """A small synthetic fleet (the committed full-model tables), its records and events."""
    d = tmp_path_factory.mktemp("fleet")
    cli(vtrack_bin, "wayside", "synth", "--fleet", "--tables", str(TABLES), "--wheels", "480",
        "--out", "syn", cwd=d)
    return d / "syn"


def test_ingest_wheels_wheel_and_stations_return_what_the_cli_writes(synthetic, tmp_path, vtrack_bin):
    db = tmp_path / "f.sqlite"
    got = fleet.ingest(synthetic / "records.csv", db, events=synthetic / "events.csv",
                       table=TABLES / "method.csv")
    assert "passages added" in str(got)
    assert got.files.loc[0, "added"] == got.files.loc[0, "rows"] - got.files.loc[0, "bad"] > 4000
    # The same file again adds nothing.
    again = fleet.ingest(synthetic / "records.csv", db, estimate=False)
    assert again.files.loc[0, "added"] == 0
    assert again.files.loc[0, "repeated"] == got.files.loc[0, "added"]
    ranked = fleet.wheels(db)
    cli(vtrack_bin, "wayside", "wheels", "--db", str(db), "--limit", "100000", "--out", "w",
        cwd=tmp_path)
    from_cli = pd.read_csv(tmp_path / "w/wheels.csv", keep_default_na=True)
    from_cli["alarms"] = from_cli["alarms"].fillna("")
    assert list(ranked.columns) == list(from_cli.columns)
    pd.testing.assert_frame_equal(ranked, from_cli)
    # Every wheel with a passage in its current history (a wheel reprofiled after its last
    # passage has none).
    assert ranked.attrs["total"] == len(ranked) and 470 <= len(ranked) <= 480
    # Ranked by P(length > 63.5 mm).
    assert ranked.p_cfr_215_103f.is_monotonic_decreasing
    top = ranked.wheel[0]
    w = fleet.wheel(db, top, table=TABLES / "method.csv")
    assert len(w.passages) >= len(w.estimate) >= 1
    assert w.estimate.p_flat.iloc[-1] == pytest.approx(ranked.p_flat[0], abs=1e-4)
    assert {"time", "station", "speed_kmh", "peak_kn", "use"} <= set(w.passages.columns)
    assert (w.passages["use"] == "used").sum() == int(w.estimate["passages"].iloc[-1])
    st = fleet.stations(db)
    assert sorted(st.factors.station) == ["S1", "S2", "S3", "S4", "S5"]
    assert (st.factors.factor_lo <= st.factors.factor).all()
    assert (st.factors.factor <= st.factors.factor_hi).all()
    assert {"station", "day", "shift", "se", "cusum_up"} <= set(st.days.columns)


def test_bad_input_raises_a_vtrack_error_naming_it(tmp_path, synthetic):
    with pytest.raises(vtrack.VtrackError, match="no such store"):
        fleet.wheels(tmp_path / "none.sqlite")
    db = tmp_path / "f.sqlite"
    fleet.ingest(synthetic / "records.csv", db, estimate=False)
    with pytest.raises(vtrack.ConfigError, match="order"):
        fleet.wheels(db, order="nonsense")
    with pytest.raises(vtrack.VtrackError, match="no passage"):
        fleet.wheel(db, "NOPE:1:L")
    bad = tmp_path / "ev.csv"
    bad.write_text("wheel,time,event\nNOPE:1:L,2026-01-03T00:00:00Z,reprofiled\n")
    with pytest.raises(vtrack.VtrackError, match="NOPE:1:L"):
        fleet.ingest(synthetic / "records.csv", db, events=bad)
    with pytest.raises(vtrack.ConfigError, match="coverage"):
        fleet.ingest(synthetic / "records.csv", db, coverage=2.0)
    with pytest.raises(vtrack.ConfigError, match="relation"):
        fleet.wheel(db, "NOPE:1:L", relation="worn")
