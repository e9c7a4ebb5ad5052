"""`hexapod import`: lab DAQ exports into the capture schema."""

import numpy as np
import pytest

from hexapod import cli, daq, importer


def write(tmp_path, name, text, encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.encode(encoding))
    return p


def test_semicolon_decimal_comma_units_header_and_footer(tmp_path):
    src = write(tmp_path, "run.txt", "Lab export\nDate;14.12.2026\n\nTime [ms];Fz LF [kN];Fz RM [N]\n"
                "0,0;0,0125;3,5\n1,0;0,0130;3,75\n2,0;0,0128;-1,25e1\nEnd of data\n")
    assert cli.main(["import", str(src)]) == 0
    cols, meta = daq.read_capture(tmp_path / "run.hexapod.csv")
    assert list(cols) == ["host_t_s", "sample", "device_t_s", "Fz_LF_N", "Fz_RM_N"]
    np.testing.assert_allclose(cols["host_t_s"], [0, 0.001, 0.002])
    np.testing.assert_allclose(cols["Fz_LF_N"], [12.5, 13.0, 12.8])
    np.testing.assert_allclose(cols["Fz_RM_N"], [3.5, 3.75, -12.5])
    assert meta["source_header"] == ["Lab export", "Date;14.12.2026"]
    assert meta["decimal"] == "," and meta["delimiter"] == ";"


def test_tab_counter_and_rate_from_header_lbf(tmp_path):
    src = write(tmp_path, "ni.txt", "Rate = 2 kHz\nsample\tload1 (N)\tload2 (lbf)\n0\t1.5\t1\n1\t1.6\t2\n")
    imp = importer.read_export(src)
    assert imp.layout.delimiter == "\t"
    np.testing.assert_allclose(imp.host_t_s, [0, 0.0005])
    np.testing.assert_allclose(imp.forces_N[:, 1], [4.4482216, 8.8964432])
    assert imp.sample.tolist() == [0, 1]


def test_whitespace_comma_file_without_names_latin1(tmp_path):
    src = write(tmp_path, "w.csv", "Ger\xe4t: Kraftmessdose\n0.0  1  2\n0.5  3  4\n1.0  5  6\n", "latin-1")
    imp = importer.read_export(src, rate_hz=10)
    assert [c.name for c in imp.channels] == ["ch1", "ch2", "ch3"]
    np.testing.assert_allclose(imp.forces_N[:, 0], [0.0, 0.5, 1.0])


def test_plain_comma_csv_with_calibration(tmp_path):
    src = write(tmp_path, "c.csv", "time,cell_mV\n0,10\n0.01,20\n")
    imp = importer.read_export(src, calibration={"cell_mV": {"gain": 2.0, "offset": 1.0}})
    np.testing.assert_allclose(imp.forces_N[:, 0], [21.0, 41.0])
    assert not imp.notes


def test_non_force_unit_without_calibration_is_noted(tmp_path):
    src = write(tmp_path, "c.csv", "time [s],cell [mV]\n0,10\n0.01,20\n")
    imp = importer.read_export(src)
    assert any("not a force unit" in n for n in imp.notes)


@pytest.mark.parametrize("text, msg", [
    ("just words\nno numbers here\n", "no block of numeric rows"),
    ("a,b\n1,2\n3,4\n", "no time column"),
    ("time [fortnight],f\n1,2\n3,4\n", "unknown unit"),
    ("time,f\n1,2\n3,4\n5,x\n6,7\n", "line"),
])
def test_bad_exports_refused_with_a_reason(tmp_path, text, msg):
    src = write(tmp_path, "bad.csv", text)
    out = tmp_path / "bad.hexapod.csv"
    with pytest.raises(ValueError, match=msg):
        importer.read_export(src)
    assert cli.main(["import", str(src)]) == 2 and not out.exists()
