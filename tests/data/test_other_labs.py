"""Records written the way other labs write them: units in the column names (INGV BRAVA and
TR2 exports, bundled in data/giacomel), gzip, NUL padding, a byte-order mark, mixed sampling
rates, Parquet with a column map; and the inputs and disks a careless user meets (/dev/null,
a FIFO, a full disk), and a catalogue read back by ``stzlab info``."""

import errno
import gzip
import json
import os
import re

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.cli import build_parser, main
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of
from tests.conftest import DATA

BRAVA = DATA / "giacomel" / "velstep7_BRAVA_expb819_basalt.txt"
TR2 = DATA / "giacomel" / "velstep3_TR2_exp013_sepiolite.txt"


def raw(path):
    """The file's numbers and header parsed by numpy alone (the independent truth)."""
    with open(path) as handle:
        header = handle.readline().rstrip("\n").split("\t")
    return header, np.loadtxt(path, skiprows=1, delimiter="\t")


# ---------------------------------------------------------------- units in names (BRAVA, TR2)
@pytest.mark.parametrize("path, sn_name", [(BRAVA, "Normal_stress(MPa)"), (TR2, "Effective_Normal_stress(MPa)")])
def test_brava_and_tr2_exports_read_with_units_and_roles(path, sn_name):
    header, values = raw(path)
    assert header == ["Time(s)", "Displ(microns)", "Friction", sn_name]
    table = data.read(path)
    assert list(table.columns) == ["time", "lp_disp", "mu", "normal_stress"]
    assert meta_of(table).units == {"time": "s", "lp_disp": "µm", "mu": "", "normal_stress": "MPa"}
    for k, name in enumerate(table.columns):
        np.testing.assert_array_equal(table[name].to_numpy(), values[:, k])
    assert any("'Displ(microns)' taken as 'lp_disp'" in w for w in meta_of(table).warnings)


def test_mixed_sampling_of_the_tr2_export_is_reported():
    _, values = raw(TR2)
    rates = meta_of(data.read(TR2)).sampling_rates_hz
    step = np.diff(values[:, 0])
    assert len(rates) > 3 and min(rates) >= 0.99 / step.max() and max(rates) <= 1.01 / step.min()


def _write(path, header, rows, sep=","):
    path.write_text(sep.join(header) + "\n" + "".join(sep.join(f"{v:.10g}" for v in r) + "\n" for r in rows))
    return path


@pytest.mark.parametrize(
    "header, expect",
    [
        (
            ["Time(ms)", "Displ [mm]", "Shear_stress_kPa", "Normal stress (MPa)"],
            {"time": 1e-3, "lp_disp": 1e3, "shear_stress": 1e-3, "normal_stress": 1.0},
        ),
        (
            ["Time [s]", "LP_Disp_um", "Shr_stress(Pa)", "Sigma_N"],
            {"time": 1.0, "lp_disp": 1.0, "shear_stress": 1e-6, "normal_stress": 1.0},
        ),
        (
            ["Time(min)", "Displ(m)", "Friction(-)", "Normal_stress(kPa)"],
            {"time": 60.0, "lp_disp": 1e6, "mu": 1.0, "normal_stress": 1e-3},
        ),
    ],
)
def test_units_in_names_are_converted_to_lab_units(tmp_path, header, expect):
    rows = np.array([[1.0, 2.0, 0.5, 10.0], [2.0, 3.0, 0.6, 10.0], [3.0, 4.0, 0.7, 10.0]])
    table = data.read(_write(tmp_path / "u.csv", header, rows))
    assert list(table.columns) == list(expect)
    for k, (name, factor) in enumerate(expect.items()):
        np.testing.assert_allclose(table[name].to_numpy(), rows[:, k] * factor, rtol=1e-12)


@pytest.mark.parametrize(
    "text",
    [
        # BRAVA's header with a tab ending every line
        "Time(s)\tDispl(microns)\tFriction\tNormal_stress(MPa)\t\n1\t2\t0.6\t20\t\n2\t3\t0.6\t20\t\n",
        # names with spaces, columns two or more spaces apart; units in brackets
        "Time (s)  Load point displacement (um)  Friction coefficient [-]  Normal stress [MPa]\n1 2 0.6 20\n2 3 0.6 20\n",
        # whitespace-separated names with a unit standing alone after each
        "Time (s) Displ (microns) Friction Normal_stress (MPa)\n1 2 0.6 20\n2 3 0.6 20\n",
        # CRLF line ends, semicolons, a units-in-name form without brackets
        "Time_s;LP_Disp_um;mu;Sigma_N\r\n1;2;0.6;20\r\n2;3;0.6;20\r\n",
    ],
)
def test_header_variants_of_the_same_record(tmp_path, text):
    path = tmp_path / "v.txt"
    path.write_bytes(text.encode())
    table = data.read(path)
    assert list(table.columns) == ["time", "lp_disp", "mu", "normal_stress"]
    np.testing.assert_array_equal(table.to_numpy(), [[1, 2, 0.6, 20], [2, 3, 0.6, 20]])


def test_a_role_is_taken_only_when_unambiguous(tmp_path):
    rows = [[0.0, 1.0, 2.0, 0.6], [1.0, 2.0, 3.0, 0.6]]
    path = _write(tmp_path / "two.csv", ["Time(s)", "Displ(microns)", "Hor_Displ(microns)", "Friction(MPa)"], rows)
    table = data.read(path)
    # two displacements: neither is the load point's; friction in MPa is not a friction
    assert list(table.columns) == ["time", "displ", "hor_displ", "friction"]
    assert meta_of(table).units["displ"] == "µm" and meta_of(table).units["friction"] == "MPa"
    notes = " ".join(meta_of(table).warnings)
    assert "could each be 'lp_disp'" in notes and "not taken as 'mu'" in notes
    mapped = data.read(path, columns={"lp_disp": "Displ(microns)"})
    np.testing.assert_array_equal(mapped["lp_disp"], [1.0, 2.0])
    assert meta_of(mapped).units["lp_disp"] == "µm"
    # brackets that are no unit keep the whole name; sigma_n is a normal stress, not newtons
    other = data.read(_write(tmp_path / "o.csv", ["time", "Shear (corrected)", "sigma_n"], rows[:1] and [[0, 1, 2]]))
    assert list(other.columns) == ["time", "shear_corrected", "normal_stress"]


def test_names_that_only_end_like_a_unit_keep_their_name(tmp_path):
    header = ["Time_s", "Cycle_N", "sigma_m", "Normal_load(N)", "Shear_load_kN"]
    table = data.read(_write(tmp_path / "n.csv", header, [[0, 1, 2, 3, 4], [1, 1, 2, 3, 4]]))
    assert list(table.columns) == ["time", "cycle_n", "sigma_m", "normal_load", "shear_load"]
    assert meta_of(table).units["normal_load"] == "N" and meta_of(table).units["shear_load"] == "kN"
    np.testing.assert_array_equal(table.iloc[0].to_numpy(), [0, 1, 2, 3, 4])  # forces kept as written


def test_mixed_sampling_rates_with_units_in_names(tmp_path):
    t = np.concatenate((np.arange(0, 10, 0.1), 10 + np.arange(0, 5, 0.01)))  # 10 Hz, then 100 Hz
    rows = np.column_stack((t * 1e3, 5 + 0.001 * t, 0.6 + 0 * t))
    table = data.read(_write(tmp_path / "m.tsv", ["Time(ms)", "Displ(mm)", "Friction"], rows, sep="\t"))
    assert list(meta_of(table).sampling_rates_hz) == [10.0, 100.0]
    assert [s[2] for s in meta_of(table).sampling_segments] == [10.0, 100.0]
    np.testing.assert_allclose(table["lp_disp"], (5 + 0.001 * t) * 1e3)


# ----------------------------------------------------------------- the reading commands
def test_columns_with_parentheses_work_on_every_reading_command(tmp_path, capsys):
    spec = "lp_disp=Displ(microns)"
    out = tmp_path / "o.csv"
    assert main(["read", str(BRAVA), "--columns", spec, "--out", str(out)]) == 0
    assert pd.read_csv(out, skiprows=[1]).columns.tolist()[:2] == ["time", "lp_disp"]
    assert main(["info", str(BRAVA), "--columns", spec, "--json"]) == 0
    assert "lp_disp" in capsys.readouterr().out
    assert main(["events", str(BRAVA), "--columns", spec, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["summary"]["n_events"] == 0
    for model in ("rsf", "stz"):
        args = build_parser().parse_args(
            [
                "fit",
                model,
                str(BRAVA),
                "--columns",
                spec,
                "--normal-stress",
                "20",
                "--format",
                "text",
                "--time",
                "11745:11749",
            ]
            + (["--stiffness", "fit"] if model == "rsf" else ["--vary", "mu2"])
        )
        assert (args.columns, args.normal_stress, args.format, args.time) == (spec, 20.0, "text", "11745:11749")
    from stzlab.cli.fit_stz import read_stz_record

    table = read_stz_record(args)
    _, values = raw(BRAVA)
    keep = (values[:, 0] >= 11745) & (values[:, 0] <= 11749)
    assert len(table) == keep.sum()
    np.testing.assert_allclose(table["shear_stress"], values[keep, 2] * 20.0)  # friction x --normal-stress


def test_fit_reads_with_the_plausibility_warnings_of_events(tmp_path, capsys):
    _, values = raw(BRAVA)
    kpa = tmp_path / "kpa.csv"  # a normal stress in kPa, labelled MPa
    _write(
        kpa,
        ["Time(s)", "Displ(microns)", "Friction", "Normal_stress(MPa)"],
        np.column_stack((values[:, :3], values[:, 3] * 1e3)),
    )
    assert main(["fit", "rsf", str(kpa), "--stiffness", "fit", "--rows", "1000:4500", "--json"]) == 0
    err = capsys.readouterr().err
    assert f"stzlab fit: warning: {kpa}: column 'normal_stress' has median" in err
    # a fit that fails after reading reports its error alone (one line, exit 2)
    assert main(["fit", "rsf", str(kpa), "--stiffness", "fit", "--rows", "1000:4500", "--max-nfev", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stzlab fit: error:")


@pytest.mark.parametrize(
    "path, window, before, after, ratio",
    [
        (BRAVA, ["--rows", "1000:4500"], (11746.5, 11747.6), (11748.2, 11749.6), 3.0),
        (TR2, ["--time", "21000:21800"], (21120, 21320), (21500, 21800), 10.0),
    ],
)
def test_fit_rsf_gives_the_sign_and_size_of_a_minus_b_the_data_show(path, window, before, after, ratio, capsys):
    """a − b against Δμss / ln(v2/v1) from the medians of the raw friction either side of
    the step (the steady states the data show), computed here with numpy alone."""
    _, values = raw(path)
    t, mu = values[:, 0], values[:, 2]
    dmu = np.median(mu[(t > after[0]) & (t < after[1])]) - np.median(mu[(t > before[0]) & (t < before[1])])
    by_hand = dmu / np.log(ratio)
    assert (
        main(["fit", "rsf", str(path), "--columns", "lp_disp=Displ(microns)", "--stiffness", "fit", *window, "--json"])
        == 0
    )
    fitted = json.loads(capsys.readouterr().out)
    a_b = fitted["params"]["a"]["value"] - fitted["params"]["b"]["value"]
    assert np.sign(a_b) == np.sign(by_hand)
    assert abs(a_b - by_hand) < 0.25 * abs(by_hand)


def test_velocity_step_records_give_no_stick_slip_events(capsys):
    for path in (BRAVA, TR2):
        assert main(["events", str(path), "--json"]) == 0
        events = json.loads(capsys.readouterr().out)["events"]
        # no stick-slip: at most one small fluctuation, far below a lab slip event's drop
        assert len(events) <= 1 and all(e["mu_drop"] < 0.01 for e in events)


# ----------------------------------------------------------------- gzip, NUL padding, BOM
def _plain(tmp_path):
    return _write(tmp_path / "plain.csv", ["Time(s)", "Shear_stress(MPa)"], [[0, 1.0], [1, 2.0], [2, 3.0]])


@pytest.mark.parametrize("name", ["r.csv.gz", "renamed.csv"])
def test_gzip_compressed_csv_is_read_transparently(tmp_path, name):
    plain = _plain(tmp_path)
    packed = tmp_path / name
    packed.write_bytes(gzip.compress(plain.read_bytes()))
    got, want = data.read(packed), data.read(plain)
    pd.testing.assert_frame_equal(got, want)
    assert "gzip-compressed file, read decompressed" in meta_of(got).warnings
    chunks = list(data.iter_chunks(packed, rows=2))
    np.testing.assert_array_equal(np.concatenate([c["shear_stress"] for c in chunks]), want["shear_stress"])


def test_gzip_of_a_binary_says_what_it_is(tmp_path):
    packed = tmp_path / "look.gz"
    packed.write_bytes(gzip.compress(b"p655\0\0\0" + bytes(range(256)) * 4))
    with pytest.raises(DataError, match=r"gzip-compressed binary \(look\?\) file; decompress it first"):
        data.read(packed)


def test_nul_padded_csv_is_read_up_to_its_padding(tmp_path):
    plain = _plain(tmp_path)
    padded = tmp_path / "padded.csv"
    padded.write_bytes(plain.read_bytes() + b"\0" * 10000)
    got = data.read(padded)
    np.testing.assert_array_equal(got["shear_stress"], [1.0, 2.0, 3.0])
    assert any("NUL bytes from byte" in w for w in meta_of(got).warnings)
    middle = tmp_path / "middle.csv"  # NUL bytes between lines of text: said, not a look binary
    middle.write_bytes(plain.read_bytes()[:30] + b"\0" * 8 + plain.read_bytes()[30:])
    with pytest.raises(DataError, match="lines of text with NUL bytes from byte 30, followed by more text"):
        data.read(middle)


def test_utf8_bom_in_a_data_file_and_in_a_loading_csv(tmp_path, capsys):
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + _plain(tmp_path).read_bytes())
    assert list(data.read(bom, columns={"time": "Time(s)"}).columns) == ["time", "shear_stress"]
    loading = tmp_path / "loading.csv"
    loading.write_bytes(b"\xef\xbb\xbfduration,velocity,normal_stress\n1,10,5\n")
    assert main(["simulate", "--loading", str(loading), "--out", str(tmp_path / "s.csv")]) == 0


# ----------------------------------------------------------------- not regular files
def test_dev_null_fifo_and_devices_are_named(tmp_path, capsys):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    for path, message in (
        ("/dev/null", "empty file"),
        (str(fifo), "not a regular file (a FIFO"),
        ("/dev/zero", "not a regular file (a character device)"),
    ):
        for command in (["info", path], ["events", path], ["fit", "rsf", path, "--stiffness", "fit", "--rows", "0:9"]):
            assert main(command) == 2  # the FIFO is never opened: no hang
            err = capsys.readouterr().err
            assert message in err and "no such file" not in err and err.count("\n") == 1
        with pytest.raises(DataError, match=re.escape(message)):
            data.read(path)


# ----------------------------------------------------------------- Parquet with a column map
def test_parquet_with_a_column_map(tmp_path, capsys):
    t = np.arange(20) * 100.0
    pd.DataFrame({"Time(ms)": t, "tau": np.linspace(1, 2, 20)}).to_parquet(tmp_path / "x.parquet")
    out = tmp_path / "o.csv"
    assert (
        main(["read", str(tmp_path / "x.parquet"), "--columns", "time=Time(ms),shear_stress=tau", "--out", str(out)])
        == 0
    )
    back = data.read(out)
    np.testing.assert_allclose(back["time"], t / 1e3)
    np.testing.assert_allclose(back["shear_stress"], np.linspace(1, 2, 20))
    chunks = list(
        data.iter_chunks(
            tmp_path / "x.parquet", rows=7, columns="time=Time(ms),shear_stress=tau", names=("time", "shear_stress")
        )
    )
    np.testing.assert_allclose(np.concatenate([c["time"] for c in chunks]), t / 1e3)
    with pytest.raises(DataError, match="column map names 'nope'"):
        data.read(tmp_path / "x.parquet", columns="time=nope")


# ----------------------------------------------------------------- a full disk
def test_full_disk_while_events_spills_names_the_directory(tmp_path, monkeypatch, capsys):
    from stzlab.data import store

    def full(values, handle):
        raise OSError(f"{values.size} requested and {values.size // 2} written")

    monkeypatch.setattr(store, "_append", full, raising=False)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    assert main(["events", str(BRAVA)]) == 2
    err = capsys.readouterr().err
    assert f"disk full in {tmp_path}" in err and "TMPDIR" in err and "requested" not in err
    assert list(tmp_path.iterdir()) == []  # the spill directory is gone


def test_full_disk_while_writing_leaves_no_file(tmp_path, monkeypatch, capsys):
    from stzlab.data import writers

    def full(*args):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(writers, "_write_csv", full)
    out = tmp_path / "o.csv"
    assert main(["read", str(BRAVA), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{out}: disk full in {tmp_path}" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------- a catalogue read back
def test_events_catalogue_is_read_back_by_info(tmp_path, capsys):
    t = np.arange(0, 100, 0.01)
    tau = 5 + 0.1 * (t % 10)  # a sawtooth: 0.1 MPa/s, then a drop of 1 MPa every 10 s
    rec = tmp_path / "saw.csv"
    pd.DataFrame({"time": t, "shear_stress": tau}).to_csv(rec, index=False)
    for suffix in (".csv", ".parquet"):
        cat = tmp_path / f"c{suffix}"
        assert main(["events", str(rec), "--out", str(cat)]) == 0
        capsys.readouterr()
        assert main(["info", str(cat), "--json"]) == 0
        info = json.loads(capsys.readouterr().out)
        assert info["format"] == "catalogue" and info["n_events"] == 9  # drops at 10, 20, ... 90 s
        assert abs(info["onsets_s"][0] - 10) < 0.1 and sum(info["event_classes"].values()) == 9
        assert main(["info", str(cat)]) == 0
        assert "event catalogue (9 event(s)" in capsys.readouterr().out
    packed = tmp_path / "packed.csv"  # a gzip-compressed catalogue under a plain name
    packed.write_bytes(gzip.compress((tmp_path / "c.csv").read_bytes()))
    assert main(["info", str(packed), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n_events"] == 9
