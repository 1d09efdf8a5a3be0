"""The progress displays: shown on a terminal after a delay, silent otherwise."""

import io

from wallimpact.progress import Progress
from wallimpact.sweep import SweepProgress


def test_run_progress_line_has_time_rate_and_eta():
    out = io.StringIO()
    bar = Progress(t_end=1.0, enabled=True, stream=out, delay=0.0, every=0.0)
    bar.update(0.25, 100)
    bar.close()
    text = out.getvalue()
    assert "t = 0.25000 / 1 s" in text and "steps/s" in text and "ETA" in text and text.endswith("\n")


def test_progress_is_silent_when_not_a_terminal():
    out = io.StringIO()  # isatty() is False
    bar = Progress(t_end=1.0, stream=out, delay=0.0, every=0.0)
    bar.update(0.5, 10)
    bar.close()
    assert out.getvalue() == ""


def test_sweep_progress_counts_and_eta():
    out = io.StringIO()
    bar = SweepProgress(total=4, jobs=2, enabled=True, stream=out)
    bar.done, bar.failed, bar.running = 1, 1, 2
    bar.show()
    text = out.getvalue()
    assert "1 done, 2 running, 1 failed, 0 waiting of 4" in text and "ETA" in text
