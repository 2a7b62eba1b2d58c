"""``nsmb replay`` faults are one line and exit 2, never a traceback."""

from __future__ import annotations

from tests.reliability.helpers import assert_one_line_error, in_process


def test_truncated_npz(short_ball, capsys):
    npz = short_ball / "trajectory.npz"
    npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])
    r = in_process(capsys, "replay", str(short_ball), "--html", str(short_ball / "x.html"))
    assert_one_line_error(r, "trajectory.npz", "corrupt or truncated")


def test_corrupted_npz(short_ball, capsys):
    npz = short_ball / "trajectory.npz"
    data = bytearray(npz.read_bytes())
    data[40:4000] = b"\x00" * (4000 - 40)
    npz.write_bytes(bytes(data))
    r = in_process(capsys, "replay", str(short_ball), "--html", str(short_ball / "x.html"))
    assert_one_line_error(r, "trajectory.npz", "corrupt or truncated")


def test_gif_into_a_missing_directory(short_ball, tmp_path, capsys):
    r = in_process(capsys, "replay", str(short_ball), "--gif", str(tmp_path / "missing" / "a.gif"))
    assert_one_line_error(r, "--gif", "does not exist")
