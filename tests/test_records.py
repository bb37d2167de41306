"""Flight records: the glossary, files and sidecars, foreign column maps, atomic writes."""
import json
import os
from importlib import resources

import numpy as np
import pandas as pd
import pytest

from lab.errors import ColumnMapError, MissingChannelsError, NotATableError, RecordError
from lab.io import atomic_path, atomic_write_bytes, atomic_write_text
from lab.records import (
    CHANNELS, UNIT_DIMENSIONS, ColumnMap, FlightRecord, read_foreign, write_foreign,
)
from lab.signals import Doublet
from lab.units import DEG_TO_RAD, FT_TO_M, G0_M_S2, KT_TO_M_S, LBF_TO_N, UNIT_FACTORS

EXAMPLE_MAP = resources.files("lab.data") / "column_maps" / "example_foreign.toml"

# Foreign round trips multiply by a unit factor on the way out and divide on the way in (and
# CSV floats are written in shortest round-trip form), so values come back within a few ulp:
# rtol = 1e-13 is ~500 ulp, far tighter than any unit slip (the smallest, kt vs m/s, is 49 %).
RTOL = 1e-13


def _record(n=500, dt=0.02, **meta) -> FlightRecord:
    """A synthetic short-period-like response to an elevator doublet (no simulator needed)."""
    t = np.arange(n) * dt
    w = 2 * np.pi * 0.7
    env = np.exp(-0.5 * t) * np.sin(w * t)
    chans = dict(
        V_tas_m_s=70.0 + 0.5 * env, V_cas_m_s=66.0 + 0.5 * env, h_m=1800.0 + 3.0 * np.sin(0.2 * t),
        alpha_rad=0.05 + 0.01 * env, theta_rad=0.06 + 0.02 * env, phi_rad=0.001 * np.cos(t),
        p_rad_s=0.002 * np.sin(3 * t), q_rad_s=0.03 * np.exp(-0.5 * t) * np.cos(w * t), r_rad_s=-0.001 * t,
        nz=1.0 + 0.2 * env, elevator_rad=Doublet(-0.02, 1.0, 0.5)(t) - 0.03, stick_force_N=40.0 * env - 5.0,
    )
    base = dict(aircraft="test-jet", condition={"V_eas_m_s": 66.0, "h_m": 1800.0}, weight_N=62000.0, cg_h=0.25,
                trim={"alpha_rad": 0.05, "elevator_rad": -0.03, "converged": True}, seed=7,
                inputs=[Doublet(-0.02, 1.0, 0.5)])
    base.update(meta)
    return FlightRecord.from_arrays(t, meta=base, **chans)


# ---- the glossary --------------------------------------------------------------------------

def test_glossary_units_are_known_and_named():
    for name, (unit, description) in CHANNELS.items():
        assert unit in UNIT_FACTORS, name
        assert description
    # a unit in every dimensional name
    for name in ("V_tas_m_s", "alpha_rad", "q_rad_s", "h_m", "stick_force_N", "qbar_Pa", "az_m_s2"):
        assert name in CHANNELS


def test_every_lab_unit_has_a_dimension():
    # if this fails, a unit was added to lab.units.UNIT_FACTORS: give it a dimension in
    # lab.records.UNIT_DIMENSIONS so column maps can check it against the channel
    assert set(UNIT_FACTORS) <= set(UNIT_DIMENSIONS)


# ---- the record ----------------------------------------------------------------------------

def test_record_basics():
    rec = _record()
    assert rec.t_s[0] == 0.0 and len(rec) == 500
    assert rec.duration_s == pytest.approx(9.98, rel=1e-14)
    assert rec.sample_rate_hz == pytest.approx(50.0, rel=1e-12)
    assert rec.meta["units"]["q_rad_s"] == "rad/s" and rec.meta["units"]["nz"] == "g"
    assert rec.meta["inputs"] == [Doublet(-0.02, 1.0, 0.5).describe()]
    assert rec.meta["lab_version"]
    assert "q_rad_s" in rec and "t_s" in rec and "beta_rad" not in rec
    assert rec.validate() == []
    text = repr(rec)
    assert "test-jet" in text and "500 samples" in text and "q_rad_s" in text and "rad/s" in text
    assert list(rec.describe().columns) == ["unit", "min", "max", "mean"]


def test_record_arrays_do_not_alias():
    rec = _record()
    q = rec["q_rad_s"]
    q[:] = 99.0
    assert rec["q_rad_s"][0] != 99.0


def test_record_requires_increasing_time():
    with pytest.raises(RecordError, match=r"strictly increasing; data row 3 \(1.0 s\) follows data row 2 \(1.0 s; 1 = the first"):
        FlightRecord.from_arrays([0.0, 1.0, 1.0], q_rad_s=[0, 0, 0])
    with pytest.raises(RecordError, match="named 't_s'.*read_foreign"):
        FlightRecord(pd.DataFrame({"time": [0.0, 1.0], "q_rad_s": [0.0, 0.0]}))
    with pytest.raises(RecordError, match=r"no finite value at data row 2 \(1 = the first row after the header\)"):
        FlightRecord.from_arrays([0.0, np.nan], q_rad_s=[0, 0])
    # a t_s column becomes the index
    rec = FlightRecord(pd.DataFrame({"t_s": [0.0, 0.5], "q_rad_s": [1.0, 2.0]}))
    assert rec.t_s.tolist() == [0.0, 0.5]


def test_unknown_columns_flagged_not_refused():
    rec = FlightRecord.from_arrays([0.0, 1.0], q_rad_s=[0, 0], Q_rads=[1, 2], note=[3, 4])
    issues = rec.validate()
    assert any("'Q_rads' is not a canonical channel (did you mean q_rad_s" in i for i in issues)
    assert rec.unknown_channels == ("Q_rads", "note")


def test_require_message():
    rec = _record()
    with pytest.raises(MissingChannelsError) as exc:
        rec.require("q_rad_s", "beta_rad", "hinge_moment_coeff")
    msg = str(exc.value)
    assert exc.value.missing == ("beta_rad", "hinge_moment_coeff")
    assert "lacks channel(s) beta_rad, hinge_moment_coeff" in msg
    assert "it has: V_tas_m_s, V_cas_m_s" in msg and "column map" in msg
    with pytest.raises(MissingChannelsError, match="beta_rad"):
        rec["beta_rad"]


def test_missing_body_velocities_say_what_air_data_would_make_them():
    """The hint names the air-data channels the record lacks, or says how to make u, v, w from them."""
    rec = FlightRecord.from_arrays([0.0, 1.0], V_tas_m_s=[50.0, 50.0], alpha_rad=[0.05, 0.05])
    with pytest.raises(MissingChannelsError, match="the record lacks beta_rad too"):
        rec.require("u_m_s", "w_m_s")
    full = FlightRecord.from_arrays([0.0, 1.0], V_tas_m_s=[50.0, 50.0], alpha_rad=[0.05, 0.05], beta_rad=[0.0, 0.0])
    with pytest.raises(MissingChannelsError, match="with_body_velocities") as exc:
        full.require("u_m_s")
    assert "lacks beta_rad" not in str(exc.value)
    with pytest.raises(MissingChannelsError) as exc:
        full.require("q_rad_s")
    assert "body velocities" not in str(exc.value)


def test_segment_and_resample():
    rec = _record()
    seg = rec.segment(1.0, 2.0)
    assert seg.t_s[0] == pytest.approx(1.0) and seg.t_s[-1] == pytest.approx(2.0) and len(seg) == 51
    assert seg.meta["segment_s"] == [1.0, 2.0] and seg.meta["aircraft"] == "test-jet"
    with pytest.raises(RecordError, match=r"no sample in \[20, 30\] s; the record spans \[0.0, 9.98\] s"):
        rec.segment(20, 30)

    r10 = rec.resample(10.0)
    assert len(r10) == 100 and r10.sample_rate_hz == pytest.approx(10.0, rel=1e-12)
    # every 10 Hz time is a 50 Hz sample time (to rounding): interpolation returns the sample
    np.testing.assert_allclose(r10["q_rad_s"], rec["q_rad_s"][::5], rtol=0, atol=1e-15)
    # linear interpolation halfway between samples is the mean of the neighbours
    r100 = rec.resample(100.0)
    np.testing.assert_allclose(r100["h_m"][1::2], 0.5 * (rec["h_m"][:-1] + rec["h_m"][1:]), rtol=1e-14)
    # zero-order hold keeps the latest sample at or before each time
    zoh = rec.resample(100.0, method="zoh")
    np.testing.assert_array_equal(zoh["h_m"][1::2], rec["h_m"][:-1])
    with pytest.raises(RecordError, match="'linear', 'zoh' or 'nearest'"):
        rec.resample(10.0, method="cubic")


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_save_load_round_trip(tmp_path, suffix):
    rec = _record(extra_note="anything JSON-able", trim={"alpha_rad": np.float64(0.05), "residuals": np.zeros(3)})
    path = rec.save(tmp_path / "sub" / f"run{suffix}")
    side = tmp_path / "sub" / f"run{suffix}.json"
    assert path.is_file() and side.is_file()
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == sorted([path.name, side.name])  # no temp files left
    doc = json.loads(side.read_text())
    assert doc["format_version"] == 1 and doc["units"]["V_tas_m_s"] == "m/s"
    back = FlightRecord.load(path)
    # parquet stores the float64 bits; the CSV is written in shortest round-trip repr and read
    # back by pandas' round-trip parser, so both are exact (the brief allows 1e-12 for CSV)
    pd.testing.assert_frame_equal(back.to_frame(), rec.to_frame(), check_exact=True)
    assert back.t_s.dtype == np.float64 and back.to_frame().index.name == "t_s"
    expected_meta = json.loads(json.dumps(rec.meta, default=lambda o: o.tolist()))
    assert back.meta == expected_meta
    assert back.meta["inputs"][0]["kind"] == "doublet"


def test_foreign_tables_with_blank_rows_a_units_row_or_no_data_say_so(tmp_path):
    """Exports as loggers write them (review): trailing blank lines are dropped (they had stopped the
    read at a NaN time, named by the lab's t_s, not the file's column); a row with data but no time
    names the file's time column and the 1-based data row; a units row under the header gets the
    skiprows hint; a header without rows says so (it had read 'sampled every inf s (nan Hz)')."""
    cmap = {"time": {"column": "Time", "unit": "s"}, "channels": {"q_rad_s": {"column": "Q", "unit": "deg/s"}}}
    body = "".join(f"{0.1 * i:.1f},{i % 3}\n" for i in range(30))
    (tmp_path / "trail.csv").write_text("Time,Q\n" + body + ",\n,\n")
    rec = read_foreign(tmp_path / "trail.csv", cmap)
    assert len(rec) == 30
    (tmp_path / "holed.csv").write_text("Time,Q\n" + body + ",1\n")
    with pytest.raises(RecordError, match=r"time column 'Time' of holed.csv has no value at data row\(s\) \[31\]"):
        read_foreign(tmp_path / "holed.csv", cmap)
    (tmp_path / "units.csv").write_text("Time,Q\ns,deg/s\n" + body)
    with pytest.raises(ColumnMapError, match=r"data row 1 .* holds 's' \(a units row under the header\? .*skiprows = \[1\]"):
        read_foreign(tmp_path / "units.csv", cmap)
    assert len(read_foreign(tmp_path / "units.csv", {**cmap, "source": {"skiprows": [1]}})) == 30
    # a blank row inside a table timed by its sample rate is a sample's place, kept (NaN): dropping
    # it had moved every later sample a step earlier (review)
    rated = {"time": {"sample_rate_hz": 10}, "channels": {"q_rad_s": {"column": "Q"}, "r_rad_s": {"column": "R"}}}
    (tmp_path / "rated.csv").write_text("Q,R\n1,1\n2,2\n,\n4,4\n5,5\n,\n")
    r = read_foreign(tmp_path / "rated.csv", rated)
    assert r.t_s.tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4])
    assert np.isnan(r["q_rad_s"][2]) and r["q_rad_s"][3] == 4.0
    # a UTF-16 export (its NUL bytes are text) and a gzipped CSV are tables pandas reads
    import gzip

    (tmp_path / "wide.csv").write_text("Time,Q\n" + body, encoding="utf-16")
    assert len(read_foreign(tmp_path / "wide.csv", {**cmap, "source": {"encoding": "utf-16"}})) == 30
    (tmp_path / "packed.csv.gz").write_bytes(gzip.compress(("Time,Q\n" + body).encode()))
    assert len(read_foreign(tmp_path / "packed.csv.gz", cmap)) == 30
    (tmp_path / "hdr.csv").write_text("Time,Q\n")
    with pytest.raises(ColumnMapError, match=r"has a header \(Time, Q\) but no data rows"):
        read_foreign(tmp_path / "hdr.csv", cmap)


def test_a_file_that_is_not_a_table_is_one_typed_error(tmp_path):
    """An image, a workbook or a text file under a table's name: one NotATableError (exit 2 on the
    command line) that says what the file is, with or without a column map; in review a PNG named
    .csv ended in a UnicodeDecodeError traceback and one named .parquet in pyarrow's ArrowInvalid."""
    from lab.cli import main

    png = b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4
    cmap = {"time": {"column": "Time"}, "channels": {"q_rad_s": {"column": "Q"}}}
    for name in ("pic.csv", "pic.parquet"):
        f = tmp_path / name
        f.write_bytes(png)
        with pytest.raises(NotATableError, match=r"is not a (CSV|Parquet) table: it is a PNG image"):
            FlightRecord.load(f)
        with pytest.raises(NotATableError, match="it is a PNG image"):
            read_foreign(f, cmap)
        assert main(["identify", str(f), "--mode", "short_period"]) == 2
    xlsx = tmp_path / "sheet.csv"
    xlsx.write_bytes(b"PK\x03\x04" + b"\x00" * 64)
    with pytest.raises(NotATableError, match="ZIP archive"):
        FlightRecord.load(xlsx)
    text = tmp_path / "notes.parquet"
    text.write_text("t_s,q_rad_s\n0,0.1\n")
    with pytest.raises(RecordError, match="cannot read .* as a Parquet table"):
        FlightRecord.load(text)
    semi = tmp_path / "semi.csv"
    semi.write_text("t_s;q_rad_s\n0;0.1\n0.5;0.2\n")
    with pytest.raises(RecordError, match="separator looks like ';'"):
        FlightRecord.load(semi)


def test_load_csv_without_sidecar(tmp_path):
    p = tmp_path / "plain.csv"
    p.write_text("t_s,q_rad_s\n0,0.1\n0.5,0.2\n")
    rec = FlightRecord.load(p)
    assert rec.t_s.tolist() == [0.0, 0.5] and rec["q_rad_s"].tolist() == [0.1, 0.2]
    assert rec.meta["units"] == {"q_rad_s": "rad/s"}
    bad = tmp_path / "other.csv"
    bad.write_text("Time,Q\n0,1\n")
    with pytest.raises(RecordError, match="has no t_s column \\(its columns: Time, Q\\); .*read_foreign"):
        FlightRecord.load(bad)
    with pytest.raises(RecordError, match="use a .csv or .parquet suffix"):
        _record().save(tmp_path / "run.xlsx")


def test_save_refuses_unjsonable_meta(tmp_path):
    rec = _record(trim={"solver": object()})
    with pytest.raises(RecordError, match=r"meta\['trim'\]\['solver'\] holds a object"):
        rec.save(tmp_path / "x.csv")
    assert not any(tmp_path.iterdir())          # nothing written, not even the data file


# ---- atomic writes -------------------------------------------------------------------------

def test_atomic_writes(tmp_path):
    target = tmp_path / "a" / "b" / "out.txt"
    atomic_write_text(target, "hello\n")
    assert target.read_text() == "hello\n"
    atomic_write_bytes(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    with pytest.raises(ZeroDivisionError):
        with atomic_path(target) as tmp:
            assert tmp.parent == target.parent and tmp.suffix == ".txt"
            tmp.write_text("half-written")
            1 / 0
    assert target.read_bytes() == b"\x00\x01"            # untouched
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]   # temp removed
    umask = os.umask(0)
    os.umask(umask)
    assert (target.stat().st_mode & 0o777) == (0o666 & ~umask)      # not mkstemp's 0600


# ---- foreign records -----------------------------------------------------------------------

def test_example_map_round_trip(tmp_path):
    """Relabel into degrees, knots, feet, g, lbf (push positive) and a ms clock, alpha in its own file."""
    rec = _record()
    cmap = ColumnMap.from_toml(EXAMPLE_MAP)
    mapped = [c for c in cmap.channels if c in rec]
    sub = FlightRecord(rec.to_frame()[mapped], rec.meta)
    files = write_foreign(sub, tmp_path / "flight_042.csv", cmap)
    assert [f.name for f in files] == ["flight_042.csv", "aoa.csv"]

    main = pd.read_csv(files[0], sep=";")
    assert list(main.columns[:3]) == ["Time_ms", "Ahrs1_bPitchRate", "Ahrs1_bRollRate"]
    # the foreign file really holds foreign units (checked against lab.units, not our own code)
    np.testing.assert_allclose(main["Time_ms"], rec.t_s * 1000.0, rtol=RTOL)
    np.testing.assert_allclose(main["Ahrs1_bPitchRate"], rec["q_rad_s"] / DEG_TO_RAD, rtol=RTOL)
    np.testing.assert_allclose(main["TAS"], rec["V_tas_m_s"] / KT_TO_M_S, rtol=RTOL)
    np.testing.assert_allclose(main["ALT"], rec["h_m"] / FT_TO_M, rtol=RTOL)
    np.testing.assert_allclose(main["NZ"], rec["nz"], rtol=RTOL)
    np.testing.assert_allclose(main["Fstick"], -rec["stick_force_N"] / LBF_TO_N, rtol=RTOL)
    assert list(pd.read_csv(files[1], sep=";").columns) == ["t", "AOA"]

    back = read_foreign(tmp_path / "flight_042.csv", EXAMPLE_MAP, require=("q_rad_s", "alpha_rad"))
    assert back.meta["aircraft"] == "Jetstream 31" and back.meta["column_map"] == str(EXAMPLE_MAP)
    np.testing.assert_allclose(back.t_s, rec.t_s, rtol=RTOL, atol=1e-15)
    for ch in mapped:
        np.testing.assert_allclose(back[ch], rec[ch], rtol=RTOL, atol=1e-15, err_msg=ch)


def test_sample_rate_map_with_own_file(tmp_path):
    """No time column anywhere: 50 Hz from start_s, alpha in its own file at the same rate."""
    rec = _record()
    spec = {
        "time": {"sample_rate_hz": 50.0},
        "source": {"file": "log.csv", "delimiter": "\t", "skiprows": 3},
        "channels": {
            "V_tas_m_s": {"column": "IAS_kmh", "unit": "km/h"},
            "h_m": {"column": "alt", "unit": "ft", "offset": 100.0},     # offset in the raw unit
            "nz": {"column": "acc_z", "unit": "m/s2", "scale": -1.0},   # body-axis az -> nz = -az/g0
            "theta_rad": {"column": "pitch", "unit": "deg"},
            "alpha_rad": {"column": "aoa", "unit": "deg", "file": "vane.csv"},
        },
        "meta": {"aircraft": "glider"},
    }
    sub = FlightRecord(rec.to_frame()[list(spec["channels"])], rec.meta)
    files = write_foreign(sub, tmp_path, spec)
    assert [f.name for f in files] == ["log.csv", "vane.csv"]
    raw = pd.read_csv(tmp_path / "log.csv", sep="\t", skiprows=3)
    assert "t_s" not in raw.columns and "Time" not in raw.columns
    np.testing.assert_allclose(raw["acc_z"], -rec["nz"] * G0_M_S2, rtol=RTOL)
    np.testing.assert_allclose(raw["alt"], rec["h_m"] / FT_TO_M - 100.0, rtol=RTOL)

    back = read_foreign(tmp_path, spec)
    assert back.meta["aircraft"] == "glider"
    # t = i / 50 Hz: identical arithmetic to the synthetic i * 0.02 up to one rounding
    np.testing.assert_allclose(back.t_s, rec.t_s, rtol=RTOL, atol=1e-15)
    for ch in spec["channels"]:
        np.testing.assert_allclose(back[ch], rec[ch], rtol=RTOL, atol=1e-15, err_msg=ch)

    # writing a record that is not at the map's rate is refused with what to do
    with pytest.raises(ColumnMapError, match="sampled at 50 Hz .*Resample it first"):
        write_foreign(sub.resample(20.0), tmp_path / "again", spec)


def test_own_file_interpolated_onto_main_time_base(tmp_path):
    (tmp_path / "main.csv").write_text("time,q\n0,0\n1,1\n2,2\n3,3\n")
    (tmp_path / "slow.csv").write_text("tt,a\n0.5,1\n2.5,3\n")
    spec = {"time": {"column": "time"},
            "channels": {"q_rad_s": {"column": "q", "unit": "deg/s"},
                         "alpha_rad": {"column": "a", "unit": "rad", "file": "slow.csv", "time_column": "tt"}}}
    rec = read_foreign(tmp_path / "main.csv", spec)
    a = rec["alpha_rad"]
    assert np.isnan(a[0]) and np.isnan(a[3])          # outside the file's span: not extrapolated
    np.testing.assert_allclose(a[1:3], [1.5, 2.5], rtol=1e-15)


def test_parquet_foreign(tmp_path):
    rec = _record()
    spec = {"time": {"column": "Time", "unit": "s"},
            "channels": {"q_rad_s": {"column": "Q", "unit": "deg/s"}, "V_tas_m_s": {"column": "TAS", "unit": "kt"}}}
    sub = FlightRecord(rec.to_frame()[["q_rad_s", "V_tas_m_s"]], rec.meta)
    write_foreign(sub, tmp_path / "x.parquet", spec)
    back = read_foreign(tmp_path / "x.parquet", spec)
    np.testing.assert_array_equal(back.t_s, rec.t_s)          # the time in s is stored bit for bit
    np.testing.assert_allclose(back["q_rad_s"], rec["q_rad_s"], rtol=RTOL)
    np.testing.assert_allclose(back["V_tas_m_s"], rec["V_tas_m_s"], rtol=RTOL)


def test_load_factor_units():
    m = ColumnMap.from_dict({"time": {"sample_rate_hz": 1}, "channels": {
        "nz": {"column": "a", "unit": "g"}, "ny": {"column": "b", "unit": "1"}, "nx": {"column": "c", "unit": "ft/s2"},
        "az_m_s2": {"column": "d", "unit": "g"}}})
    assert m.channels["nz"].factor == 1.0 and m.channels["ny"].factor == 1.0
    assert m.channels["nx"].factor == pytest.approx(FT_TO_M / G0_M_S2, rel=1e-15)
    assert m.channels["az_m_s2"].factor == G0_M_S2     # on an acceleration, g is 9.80665 m/s2
    with pytest.raises(ColumnMapError, match="nz is a load factor.*use one of: g, 1, m/s2"):
        ColumnMap.from_dict({"time": {"sample_rate_hz": 1}, "channels": {"nz": {"column": "a", "unit": "deg"}}})


# ---- foreign error paths -------------------------------------------------------------------

def _map(**channels):
    return {"time": {"column": "T"}, "channels": channels or {"q_rad_s": {"column": "Q", "unit": "deg/s"}}}


@pytest.mark.parametrize("spec, message", [
    (_map(q_rad_sec={"column": "Q"}), "unknown canonical channel 'q_rad_sec' \\(did you mean q_rad_s.*canonical channels: t_s, V_tas_m_s"),
    (_map(q_rad_s={"column": "Q", "unit": "deg/sec"}), "unknown unit 'deg/sec' for q_rad_s; units for an angular rate: rad/s, deg/s, rpm.*all known units"),
    (_map(V_tas_m_s={"column": "V", "unit": "deg"}), "unit 'deg' is an angle but V_tas_m_s is a speed \\[m/s\\]; use one of: m/s, ft/s, kt"),
    (_map(q_rad_s={"column": "Q", "units": "deg/s"}), "unknown key for channel q_rad_s 'units'; valid: column, unit, scale"),
    (_map(q_rad_s={"unit": "deg/s"}), "q_rad_s has no column"),
    (_map(q_rad_s={"column": "Q", "scale": 0}), "scale must be finite and non-zero"),
    (_map(t_s={"column": "T"}), "t_s is the time base: map it in \\[time\\]"),
    ({"time": {"column": "T"}}, "maps no channels"),
    ({"channels": {"q_rad_s": "Q"}}, "\\[time\\] needs exactly one of column .* or sample_rate_hz"),
    ({"time": {"column": "T", "sample_rate_hz": 10}, "channels": {"q_rad_s": "Q"}}, "exactly one of"),
    ({"time": {"column": "T", "unit": "hours"}, "channels": {"q_rad_s": "Q"}}, "unknown time unit 'hours'.*time units: s, ms, min"),
    ({"time": {"column": "T"}, "chanels": {}}, "unknown section 'chanels'; valid: time, source, channels, meta"),
    ({"time": {"column": "T"}, "source": {"sep": ";"}, "channels": {"q_rad_s": "Q"}}, "unknown key in \\[source\\] 'sep'; valid: file, format, delimiter"),
])
def test_column_map_errors(spec, message):
    with pytest.raises(ColumnMapError, match=message):
        ColumnMap.from_dict(spec)


def test_toml_errors(tmp_path):
    with pytest.raises(ColumnMapError, match="no column map at"):
        ColumnMap.from_toml(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[time\ncolumn = 1")
    with pytest.raises(ColumnMapError, match="bad.toml is not valid TOML"):
        ColumnMap.from_toml(bad)
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('[time]\ncolumn = "T"\n[channels]\nalpha = { column = "AOA", unit = "deg" }\n')
    with pytest.raises(ColumnMapError, match="unknown canonical channel 'alpha'.*in .*wrong.toml"):
        ColumnMap.from_toml(wrong)


def test_read_foreign_data_errors(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text("T,Q,TAS\n0,1,100\n1,2,101\n")
    with pytest.raises(ColumnMapError, match="column 'q' \\(for q_rad_s\\) is not in log.csv \\(did you mean Q\\?\\); its columns are: T, Q, TAS"):
        read_foreign(p, _map(q_rad_s={"column": "q", "unit": "deg/s"}))
    with pytest.raises(ColumnMapError, match="column 'Time' \\(time\\) is not in log.csv.*its columns are: T, Q, TAS"):
        read_foreign(p, {"time": {"column": "Time"}, "channels": {"q_rad_s": "Q"}})
    with pytest.raises(MissingChannelsError, match="lacks channel\\(s\\) alpha_rad; it has: q_rad_s"):
        read_foreign(p, _map(), require=("alpha_rad",))
    with pytest.raises(ColumnMapError, match="no data file at .*nothere.csv"):
        read_foreign(tmp_path / "nothere.csv", _map())
    with pytest.raises(ColumnMapError, match="name the main data file in \\[source\\] file"):
        read_foreign(tmp_path, _map())
    (tmp_path / "text.csv").write_text("T,Q\n0,1\n1,high\n")
    with pytest.raises(ColumnMapError, match="column 'Q' \\(for q_rad_s\\) in text.csv is not numeric: data row 2 \\(counting the first row after the header as 1\\) holds 'high'"):
        read_foreign(tmp_path / "text.csv", _map())
    (tmp_path / "dup.csv").write_text("T,Q\n0,1\n1,2\n1,3\n")
    with pytest.raises(RecordError, match="time column 'T' of dup.csv must increase from sample to sample; data row 3"):
        read_foreign(tmp_path / "dup.csv", _map())
    with pytest.raises(MissingChannelsError, match="lacks channel\\(s\\) q_rad_s"):
        write_foreign(FlightRecord.from_arrays([0.0, 1.0], h_m=[0, 1]), tmp_path / "o.csv", _map())


def test_unmapped_units_default_to_si(tmp_path):
    p = tmp_path / "si.csv"
    p.write_text("time,alpha,mach\n0,0.1,0.3\n1,0.2,0.31\n")
    rec = read_foreign(p, {"time": {"column": "time"}, "channels": {"alpha_rad": "alpha", "mach": {"column": "mach"}}})
    assert rec["alpha_rad"].tolist() == [0.1, 0.2] and rec["mach"].tolist() == [0.3, 0.31]


def test_bad_column_map_numbers_and_bad_files_give_typed_errors(tmp_path):
    """User-written TOML and files from elsewhere: one typed error each, never a bare traceback."""
    base = {"time": {"column": "T", "unit": "s"}, "channels": {"q_rad_s": {"column": "Q", "unit": "deg/s"}}}
    for key, bad in (("scale", "minus one"), ("offset", "x"), ("scale", float("nan"))):
        d = {"time": dict(base["time"]), "channels": {"q_rad_s": {**base["channels"]["q_rad_s"], key: bad}}}
        with pytest.raises(ColumnMapError, match=f"q_rad_s {key}"):
            ColumnMap.from_dict(d)
    with pytest.raises(ColumnMapError, match="start_s"):
        ColumnMap.from_dict({"time": {"sample_rate_hz": 10, "start_s": "soon"}, "channels": base["channels"]})
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(RecordError, match="empty"):
        FlightRecord.load(empty)
    rec = FlightRecord.from_arrays([0.0, 0.1], q_rad_s=[0.0, 0.1])
    p = rec.save(tmp_path / "r.csv")
    FlightRecord.sidecar_path(p).write_text("[1, 2]")
    with pytest.raises(RecordError, match="not a flightlab record sidecar"):
        FlightRecord.load(p)


def test_a_logger_s_missing_value_marker_is_one_clear_error(tmp_path):
    """-999 in some samples of a column is a logger's gap, not a measurement: read as a number it
    is a spike the fits take for data. One ColumnMapError naming the column and the fix; declared
    as na_values, the samples read as missing (NaN)."""
    t = np.arange(50) * 0.1
    az = np.full(50, -1.0)
    az[[7, 30]] = -999.0
    pd.DataFrame({"TIME": t, "NZ": az}).to_csv(tmp_path / "log.csv", index=False)
    cmap = {"time": {"column": "TIME", "unit": "s"}, "channels": {"az_m_s2": {"column": "NZ", "unit": "g"}}}
    with pytest.raises(ColumnMapError, match=r"column 'NZ' \(for az_m_s2\) holds -999 in 2 of 50 samples.*na_values"):
        read_foreign(tmp_path / "log.csv", cmap)
    rec = read_foreign(tmp_path / "log.csv", {**cmap, "source": {"na_values": ["-999"]}})
    assert np.isnan(rec["az_m_s2"][[7, 30]]).all() and rec["az_m_s2"][0] == pytest.approx(-G0_M_S2)
    # a marker value among the column's own values is data: a whole-foot altitude about 10 000 ft
    h = 10000.0 + np.round(20 * np.sin(np.arange(50) / 5.0))
    h[[3, 9]] = 9999.0
    pd.DataFrame({"TIME": t, "ALT": h}).to_csv(tmp_path / "alt.csv", index=False)
    alt = read_foreign(tmp_path / "alt.csv", {"time": {"column": "TIME", "unit": "s"},
                                              "channels": {"h_m": {"column": "ALT", "unit": "ft"}}})
    assert alt["h_m"][3] == pytest.approx(9999.0 * FT_TO_M)
    everywhere = np.full(50, -999.0)          # a column that is all the marker is left to other checks
    pd.DataFrame({"TIME": t, "NZ": everywhere}).to_csv(tmp_path / "flat.csv", index=False)
    read_foreign(tmp_path / "flat.csv", cmap)


def test_a_repeated_time_stamp_names_the_user_s_column_and_row(tmp_path):
    """A logger that wrote one sample twice: the error names the table's own time column and the
    data row (the first after the header being 1), not the lab's t_s and a zero-based index."""
    t = np.arange(20) * 0.1
    t[12] = t[11]
    pd.DataFrame({"Time": t * 1000.0, "Q": np.zeros(20)}).to_csv(tmp_path / "dup.csv", index=False)
    cmap = {"time": {"column": "Time", "unit": "ms"}, "channels": {"q_rad_s": {"column": "Q", "unit": "deg/s"}}}
    with pytest.raises(RecordError, match=r"time column 'Time' of dup.csv .* data row 13 .*repeats data row 12's "
                                          r"time \(1100 after 1100 ms\)\. Drop the duplicated samples"):
        read_foreign(tmp_path / "dup.csv", cmap)


def test_clock_time_stamps(tmp_path):
    """A logger's hh:mm:ss.fff time column: declared as unit "hh:mm:ss" it reads as seconds since
    midnight (a midnight passed adds a day), and writes back the same way; undeclared, one clear
    error naming the unit to give."""
    clock = ["23:59:59.800", "23:59:59.900", "00:00:00.000", "00:00:00.100"]
    pd.DataFrame({"UTC": clock, "Q": [0.0, 1.0, 2.0, 3.0]}).to_csv(tmp_path / "clock.csv", index=False)
    cmap = {"time": {"column": "UTC", "unit": "hh:mm:ss"}, "channels": {"q_rad_s": {"column": "Q", "unit": "deg/s"}}}
    rec = read_foreign(tmp_path / "clock.csv", cmap)
    np.testing.assert_allclose(rec.t_s, 86399.8 + 0.1 * np.arange(4), atol=1e-9)
    write_foreign(rec, tmp_path / "again.csv", cmap)
    np.testing.assert_allclose(read_foreign(tmp_path / "again.csv", cmap).t_s, rec.t_s, atol=1e-6)
    with pytest.raises(ColumnMapError, match="holds clock times .* declare its unit as 'hh:mm:ss'"):
        read_foreign(tmp_path / "clock.csv", {**cmap, "time": {"column": "UTC", "unit": "s"}})
    pd.DataFrame({"UTC": ["10:00:00", "ten past"], "Q": [0.0, 1.0]}).to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(ColumnMapError, match="data row 2 holds 'ten past'"):   # counted from 1, as every message
        read_foreign(tmp_path / "bad.csv", cmap)


def test_record_outputs_removes_only_the_labs_own_unchanged_files(tmp_path):
    """A re-run removes what the same writer wrote before and not again; never a file changed since, one
    another writer lists now, a symbolic link (its target stays), or anything outside the directory (review)."""
    import os
    import time

    from lab.io import OUTPUTS_MANIFEST, atomic_write_text, record_outputs

    d = tmp_path / "rep"
    for n in ("a.png", "b.png", "c.png", "sub/s.csv", "notes.txt"):
        atomic_write_text(d / n, "x")
    atomic_write_text(tmp_path / "outside.txt", "x")
    record_outputs(d, [d / "a.png", d / "b.png", d / "c.png", d / "sub/s.csv", tmp_path / "outside.txt"], writer="w")
    (d / "b.png").unlink()
    os.symlink(d / "notes.txt", d / "b.png")
    time.sleep(0.02)
    (d / "c.png").write_text("edited by the user")
    record_outputs(d, [d / "a.png"], writer="other")
    assert record_outputs(d, [], writer="w") == ["sub/s.csv"]
    assert not (d / "sub").exists()                              # emptied, so removed
    for n in ("a.png", "c.png", "notes.txt"):
        assert (d / n).exists(), n
    assert (d / "b.png").is_symlink() and (tmp_path / "outside.txt").exists()
    assert set(__import__("json").loads((d / OUTPUTS_MANIFEST).read_text())) == {"w", "other"}


def test_a_channel_file_on_another_time_unit_is_said_so(tmp_path):
    """A channel from its own file whose time column is in seconds while the main file's is in ms (the file
    then takes the main unit) meets the record in a sliver: one ColumnMapError naming the spans and the
    time_unit, not 'no samples in the segment' from every method (review)."""
    import numpy as np
    import pandas as pd

    from lab.errors import ColumnMapError
    from lab.records import read_foreign

    t_ms = np.arange(0, 20000, 50)
    pd.DataFrame({"Time_ms": t_ms, "Q": np.sin(t_ms / 1000.0)}).to_csv(tmp_path / "main.csv", index=False)
    t_s = np.arange(0, 20, 0.05)
    pd.DataFrame({"t": t_s, "AOA": np.cos(t_s)}).to_csv(tmp_path / "aoa.csv", index=False)
    base = ('[time]\ncolumn = "Time_ms"\nunit = "ms"\n[channels]\nq_rad_s = { column = "Q", unit = "rad/s" }\n'
            'alpha_rad = { column = "AOA", unit = "rad", file = "aoa.csv", time_column = "t"')
    (tmp_path / "bad.toml").write_text(base + " }\n")
    with pytest.raises(ColumnMapError, match=r"alpha_rad from aoa.csv covers t = 0 \.\. 0\.01995 s .*read as ms"):
        read_foreign(tmp_path / "main.csv", tmp_path / "bad.toml")
    (tmp_path / "good.toml").write_text(base + ', time_unit = "s" }\n')
    rec = read_foreign(tmp_path / "main.csv", tmp_path / "good.toml")
    assert np.allclose(rec["alpha_rad"], np.cos(t_ms / 1000.0), atol=2e-3)


def test_clock_times_with_a_decimal_comma_and_clock_segment_bounds(tmp_path):
    """A decimal-comma export writes its clock as 12:34:56,250: read with [source] decimal = "," (it was
    refused), and `identify --start-s` takes the same clock (hh:mm:ss[.fff]), in seconds since midnight."""
    import numpy as np

    from lab.cli import _record_time
    from lab.records import read_foreign

    (tmp_path / "c.csv").write_text("UTC;Q\n12:34:56,000;0,5\n12:34:56,250;0,25\n12:34:56,500;0,125\n")
    (tmp_path / "c.toml").write_text('[source]\ndelimiter = ";"\ndecimal = ","\n[time]\ncolumn = "UTC"\n'
                                     'unit = "hh:mm:ss"\n[channels]\nq_rad_s = { column = "Q", unit = "rad/s" }\n')
    rec = read_foreign(tmp_path / "c.csv", tmp_path / "c.toml")
    assert np.allclose(rec.t_s, [45296.0, 45296.25, 45296.5]) and np.allclose(rec["q_rad_s"], [0.5, 0.25, 0.125])
    assert _record_time("12:34:56.25") == 45296.25 and _record_time("12:34:56,25") == 45296.25
    assert _record_time("3.5") == 3.5
    with pytest.raises(Exception, match="give seconds, or a clock time"):
        _record_time("12:34")
