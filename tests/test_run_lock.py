"""A run folder has one writer (``run_tools.run_lock``) and is checked writable before a
training starts (``run_tools.writable``)."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from run_tools.errors import UsageError
from run_tools.run_lock import (
    LOCK_FILE,
    RunFolderLock,
    RunFolderLocked,
    ensure_unlocked,
    lock_holder,
)
from run_tools.writable import check_writable

REPO = Path(__file__).resolve().parents[1]


def hold_lock_in_another_process(run_dir: Path) -> subprocess.Popen:
    """A process that takes ``run_dir``'s lock, says so on stdout and waits for stdin."""
    code = ("import sys; from pathlib import Path; from run_tools.run_lock import "
            f"RunFolderLock; lock = RunFolderLock(Path({str(run_dir)!r})).acquire(); "
            "print('locked', flush=True); sys.stdin.read(); lock.release()")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


def test_a_second_writer_fails_naming_the_holder(tmp_path: Path) -> None:
    holder = hold_lock_in_another_process(tmp_path)
    try:
        owner = json.loads((tmp_path / LOCK_FILE).read_text())
        assert owner["pid"] == holder.pid and owner["host"] == socket.gethostname()
        expected = f"pid {holder.pid} on host {socket.gethostname()}"
        assert expected in lock_holder(tmp_path)
        with pytest.raises(RunFolderLocked, match=f"--resume {tmp_path} is in use by another "
                                                  f"training: {expected}"):
            RunFolderLock(tmp_path, "--resume").acquire()
        with pytest.raises(RunFolderLocked, match=expected):
            ensure_unlocked(tmp_path, "--run-dir")
    finally:
        holder.communicate("", timeout=30)
    assert holder.returncode == 0
    assert not (tmp_path / LOCK_FILE).exists()  # a clean exit removes the file
    assert lock_holder(tmp_path) is None
    with RunFolderLock(tmp_path):  # and the folder is free again
        assert f"pid {os.getpid()} on host" in lock_holder(tmp_path)


def test_the_lock_of_a_killed_process_is_taken_over_with_a_warning(tmp_path: Path,
                                                                   capsys) -> None:
    holder = hold_lock_in_another_process(tmp_path)
    holder.kill()  # the OS releases its flock; the file stays behind
    holder.wait(timeout=30)
    assert (tmp_path / LOCK_FILE).is_file() and lock_holder(tmp_path) is None
    with RunFolderLock(tmp_path) as lock:
        owner = json.loads(lock.path.read_text())
        assert owner["pid"] == os.getpid()
        with pytest.raises(RunFolderLocked):  # another open file of this process is refused
            RunFolderLock(tmp_path).acquire()
    err = capsys.readouterr().err
    assert f"taking over the stale lock of pid {holder.pid} on host" in err, err
    assert not (tmp_path / LOCK_FILE).exists()


def test_no_lock_file_means_no_holder_and_no_warning(tmp_path: Path, capsys) -> None:
    assert lock_holder(tmp_path) is None
    ensure_unlocked(tmp_path, "--run-dir")
    with RunFolderLock(tmp_path):
        pass
    assert capsys.readouterr().err == ""


def test_unwritable_folders_are_named(tmp_path: Path, monkeypatch) -> None:
    """Root may write anywhere (chmod stops nothing in these tests), so ``os.access`` is
    monkeypatched to refuse one folder."""
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    check_writable(run, ("checkpoints", "logs"))
    real_access = os.access
    refused = run / "checkpoints"
    monkeypatch.setattr(os, "access", lambda path, mode: Path(path) != refused
                        and real_access(path, mode))
    with pytest.raises(UsageError, match=f"{refused} is not writable"):
        check_writable(run, ("checkpoints", "logs"))
    check_writable(run, ("logs",))  # logs/ does not exist: it would be created in run/
    refused = tmp_path
    new = tmp_path / "new" / "run"
    with pytest.raises(UsageError, match=f"{new} is not writable \\(it would be created in "
                                         f"{tmp_path}\\)"):
        check_writable(new, ("checkpoints",))
    (tmp_path / "file").write_text("")
    with pytest.raises(UsageError, match="cannot be a folder"):
        check_writable(tmp_path / "file" / "run")
