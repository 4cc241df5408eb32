"""The sssbathy executable's signal handling: a SIGTERM leaves no temporary file behind."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

from sssbathy.cli.entry import TERMINATED

WRITER = """
import sys, time
from pathlib import Path
from sssbathy.cli.entry import install_signal_handlers
from sssbathy.atomic import atomic_path
install_signal_handlers()
with atomic_path(Path(sys.argv[1])) as tmp:
    tmp.write_text("half an output")
    print("writing", flush=True)
    time.sleep(60)
"""


def test_sigterm_while_writing_removes_the_temporary_file(tmp_path: Path) -> None:
    target = tmp_path / "depth.tif"
    target.write_text("the previous output")
    process = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == "writing"
        assert len(list(tmp_path.glob(".depth.*part*"))) == 1
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=30) == TERMINATED
    finally:
        process.kill()
    assert not list(tmp_path.glob(".depth.*part*"))
    assert target.read_text() == "the previous output"


def test_the_executable_runs_through_the_entry_point() -> None:
    result = subprocess.run([sys.executable, "-m", "sssbathy", "--version"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and "sssbathy" in result.stdout


SLOW_IMPORT = """
import importlib.abc, sys, time
class SlowCommandGroup(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "sssbathy.cli.main":  # stands for torch, rasterio and the rest still loading
            print("importing", flush=True)
            time.sleep(60)
        return None
sys.meta_path.insert(0, SlowCommandGroup())
sys.argv = ["sssbathy", "--version"]
from sssbathy.cli.entry import main
main()
"""


def test_ctrl_c_during_the_start_up_imports_is_one_line() -> None:
    from sssbathy.cli.entry import INTERRUPTED

    from tests.conftest import default_sigint

    process = subprocess.Popen([sys.executable, "-c", SLOW_IMPORT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=default_sigint)
    try:
        assert process.stdout.readline().strip() == "importing"
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == INTERRUPTED
    finally:
        process.kill()
    assert process.stderr.read().strip() == "Aborted!"
