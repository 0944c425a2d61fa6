"""The shared progress bar: shown on a terminal, silent when stderr is a file or a pipe."""

import io

from stzlab.explore import sweep
from stzlab.explore.progress import progress


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_bar_on_a_terminal_counts_every_step_and_a_log_gets_nothing():
    for stream in (Terminal(), io.StringIO()):
        with progress(4, "sweep", unit="point", initial=1, stream=stream) as bar:
            for _ in range(3):
                bar.update()
            bar.write("one line per result", file=stream)
        text = stream.getvalue()
        if stream.isatty():
            assert "sweep: 100%" in text and "4/4" in text and "1/4" in text  # resumed at 1 of 4
        else:
            assert text == "one line per result\n"


def test_a_sweep_run_with_progress_writes_nothing_to_captured_stderr(capfd):
    """Under pytest stderr is not a terminal: the bar stays silent and the run is unchanged."""
    pts = sweep.grid({"normal_stress": [8.0]}, preset="table1-r0x10", duration=60.0)
    quiet = sweep.run(pts, jobs=1, progress=True)
    assert capfd.readouterr().err == ""
    assert quiet.n_events.iloc[0] >= 2
