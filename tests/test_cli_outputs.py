"""Output paths that cannot be written are refused before any solve: one line on stderr,
exit 2, nothing written (every command that writes: lift, unload, carry, deliver, sweep)."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from deliversim.cli import main
from deliversim.cli_errors import UsageError
from deliversim.output_paths import check_out_dir, check_out_file

WRITERS = ("lift", "unload", "carry", "deliver", "sweep")


def _listing(root):
    return sorted((str(p.relative_to(root)), p.is_dir() or p.read_text()) for p in root.rglob("*"))


@pytest.fixture
def a_file(tmp_path):
    f = tmp_path / "taken"
    f.write_text("mine")
    return f


def _refused(capsys, tmp_path, argv: list[str], says: str) -> None:
    before = _listing(tmp_path)
    t0 = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - t0 < 5.0  # refused before any solve
    out, err = capsys.readouterr()
    assert err.startswith("deliversim: error: ") and err.count("\n") == 1 and says in err, err
    assert "Traceback" not in err and out == ""
    assert _listing(tmp_path) == before  # nothing written, no folder made


@pytest.mark.parametrize("command", WRITERS)
def test_out_that_is_a_file_is_refused(command, a_file, tmp_path, capsys):
    _refused(capsys, tmp_path, [command, "--out", str(a_file)], "is a file; give a folder")


@pytest.mark.parametrize("command", WRITERS)
def test_out_below_a_file_is_refused(command, a_file, tmp_path, capsys):
    _refused(capsys, tmp_path, [command, "--out", str(a_file / "run")], f"{a_file} is a file, so no folder")


@pytest.mark.parametrize("command", WRITERS)
def test_out_that_cannot_be_created_is_refused(command, tmp_path, capsys):
    _refused(capsys, tmp_path, [command, "--out", "/proc/x"], "cannot write in /proc")


@pytest.mark.parametrize("command", ("lift", "unload", "carry", "deliver"))
@pytest.mark.parametrize(("option", "name"), [("--rerun", "r.rrd"), ("--video", "v.mp4")])
def test_recording_and_video_files_are_checked(command, option, name, a_file, tmp_path, capsys):
    out = ["--out", str(tmp_path / "run")]
    _refused(capsys, tmp_path, [command, *out, option, f"/proc/x/{name}"], "cannot write in /proc")
    _refused(capsys, tmp_path, [command, *out, option, str(a_file / name)], "is a file, so no folder")
    (tmp_path / name).mkdir()
    _refused(capsys, tmp_path, [command, *out, option, str(tmp_path / name)], "is a folder; give a file name")


def test_a_folder_that_can_be_made_passes_and_nothing_is_made(tmp_path):
    check_out_dir(tmp_path / "a" / "b" / "run")
    check_out_dir(tmp_path)
    check_out_file(tmp_path / "new" / "r.rrd", "--rerun", ".rrd")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(UsageError, match="must end in .mp4"):
        check_out_file(tmp_path / "v.avi", "--video", ".mp4")


def test_the_real_command_refuses_in_a_fresh_process(tmp_path):
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    p = subprocess.run([sys.executable, "-m", "deliversim.cli", "lift", "--out", "/proc/x"], capture_output=True,
                       text=True, env=env, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.startswith("deliversim: error: --out /proc/x: cannot write in /proc")
    assert p.stderr.count("\n") == 1
