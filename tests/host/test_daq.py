"""DAQ line parsing and calibration."""

import numpy as np
import pytest

from hexapod import daq


def fmt3(**kw):
    return daq.LineFormat(3, **kw)


def test_lines_split_across_chunks_and_any_line_end():
    p = daq.LineParser(fmt3())
    b1 = p.feed(b"1,10.5,100,200,300\r\n2,11.5,1", 1.0)
    b2 = p.feed(b"01,201,301\r3,12.5,102,202,302\n", 2.0)
    assert b1.counter.tolist() == [1] and b2.counter.tolist() == [2, 3]
    assert b2.raw.tolist() == [[101, 201, 301], [102, 202, 302]]
    assert b2.device_t_s == pytest.approx([0.0115, 0.0125])
    assert b1.n_malformed == b2.n_malformed == 0


@pytest.mark.parametrize("bad", [
    b"1,2,3,4", b"1,2,3,4,5,6", b"1,2,x,4,5", b"1,,3,4,5", b",1,2,3,4", b"1,2,3,4,", b"1,2,3-4,5,6",
    b"ERR overflow", b"\x00\xff", b"1,2,3e,4,5",
])
def test_malformed_lines_counted_never_returned(bad):
    p = daq.LineParser(fmt3())
    blk = p.feed(b"7,1,1,2,3\n" + bad + b"\n8,2,4,5,6\n", 0.0)
    assert blk.counter.tolist() == [7, 8]
    assert blk.raw.tolist() == [[1, 2, 3], [4, 5, 6]]
    assert blk.n_malformed == 1 and blk.malformed_examples == [bad]


def test_without_counter_and_time():
    p = daq.LineParser(fmt3(counter=False, device_time=False))
    blk = p.feed(b"1.5,-2,3e2\n", 0.0)
    assert blk.counter is None and blk.device_t_s is None
    assert blk.raw.tolist() == [[1.5, -2.0, 300.0]]


def test_host_time_backdated_by_wire_time_and_monotonic():
    byte_s = 10 / 1_000_000
    p = daq.LineParser(fmt3(), byte_time_s=byte_s)
    chunk = b"1,0,1,2,3\n2,0,1,2,3\n"                  # 10 bytes each
    blk = p.feed(chunk, 5.0)
    assert blk.host_t_s == pytest.approx([5.0 - 10 * byte_s, 5.0])
    later = p.feed(b"3,0,1,2,3\n" * 3, 4.0)              # clock cannot run backwards
    assert np.all(np.diff(np.r_[blk.host_t_s, later.host_t_s]) >= 0)


def test_a_never_ending_line_is_dropped_as_malformed():
    p = daq.LineParser(fmt3())
    blk = p.feed(b"9" * (daq.MAX_LINE_BYTES + 1), 0.0)
    assert blk.n_malformed == 1 and len(blk) == 0
    assert len(p.feed(b"\n1,0,1,2,3\n", 0.0)) == 1


def test_partial_last_line_flushed_on_disconnect():
    p = daq.LineParser(fmt3())
    p.feed(b"1,0,1,2,3\n2,0,1", 0.0)
    assert p.flush() == 1 and p.flush() == 0


def test_calibration_gain_offset_and_tare():
    ch = daq.make_channels("LF,RM", {"LF": {"gain": 0.5, "offset": -1.0}})
    raw = np.array([[10.0, 3.0], [20.0, 4.0]])
    np.testing.assert_allclose(daq.calibrate(raw, ch), [[4.0, 3.0], [9.0, 4.0]])
    np.testing.assert_allclose(daq.calibrate(raw, ch, np.array([-4.0, -3.0])), [[0.0, 0.0], [5.0, 1.0]])


@pytest.mark.parametrize("spec, cal, msg", [
    ("LF,LF", None, "repeat"), ("1x", None, "letters"), ("LF", {"RM": {"gain": 1}}, "unknown channel"),
    ("LF", {"LF": {"gian": 1}}, "unknown key"), (0, None, "1..64"),
])
def test_bad_channel_specs_refused(spec, cal, msg):
    with pytest.raises(ValueError, match=msg):
        daq.make_channels(spec, cal)


def test_calibration_file(tmp_path):
    f = tmp_path / "cal.toml"
    f.write_text("[LF]\ngain = 0.01\noffset = -20.48\n")
    ch = daq.make_channels("LF", daq.load_calibration(f))
    assert (ch[0].gain_N_per_unit, ch[0].offset_N) == (0.01, -20.48)
    f.write_text("gain = 3\n")
    with pytest.raises(ValueError, match="one \\[channel\\] table"):
        daq.load_calibration(f)


def test_rows_round_trip_through_the_csv(tmp_path):
    t = np.array([0.0, 0.001]); s = np.array([5, 6]); f = np.array([[1.25, -2.5], [3.0, 4.0]])
    out = tmp_path / "x.csv"
    ch = daq.make_channels("a,b")
    out.write_text(",".join(daq.columns(ch, False)) + "\n" + daq.format_rows(t, s, None, f))
    cols, meta = daq.read_capture(out)
    assert list(cols) == ["host_t_s", "sample", "a_N", "b_N"] and meta == {}
    np.testing.assert_allclose(cols["b_N"], [-2.5, 4.0])
