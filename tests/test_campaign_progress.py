"""The campaign's progress: a bar on a terminal; in a log file, one line per finished run and
one progress line a minute instead of a bar rewritten in place."""
import io
import sys
import time

import ngf.campaign.execute as ex


def test_off_a_terminal_progress_is_one_line_per_run_and_one_a_minute(monkeypatch, capsys):
    monkeypatch.setattr(ex, "PROGRESS_EVERY", 0.2)        # the minute, shortened
    bar = ex._Bar(4e6, 2, True)
    bar.update({0: (1e6, 2e6, 2e6)})
    assert capsys.readouterr().err == ""                  # less than PROGRESS_EVERY since the start
    time.sleep(0.25)
    bar.update({0: (1e6, 2e6, 2e6)})
    bar.update({0: (1.5e6, 2e6, 2e6)})                    # right after the last line: none
    bar.finish(2e6, 2e6, "planar_a.nc")
    bar.close()
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = err.splitlines()
    assert len(lines) == 2, err
    assert lines[0].startswith("campaign: 0/2 runs, 1.00M/4.00M grain-steps, "), err
    assert " elapsed, ETA " in lines[0], err
    assert lines[1].startswith("campaign: finished planar_a.nc (1/2 runs, 2.00M/4.00M grain-steps, "), err


def test_on_a_terminal_progress_is_the_bar(monkeypatch):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    monkeypatch.setattr(ex, "PROGRESS_EVERY", 0.0)
    bar = ex._Bar(4e6, 2, True)
    bar.update({0: (1e6, 2e6, 2e6)})
    bar.finish(2e6, 2e6, "planar_a.nc")
    bar.close()
    out = term.getvalue()
    assert "\r" in out and "campaign 1/2 runs" in out and "grain-step" in out
    assert "finished" not in out


def test_no_progress_with_quiet(monkeypatch, capsys):
    monkeypatch.setattr(ex, "PROGRESS_EVERY", 0.0)
    bar = ex._Bar(4e6, 2, False)
    bar.update({0: (1e6, 2e6, 2e6)})
    bar.finish(2e6, 2e6, "planar_a.nc")
    bar.close()
    assert capsys.readouterr().err == ""
