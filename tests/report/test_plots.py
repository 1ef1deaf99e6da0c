"""The figures of --plot: drawn (not blank, several colours, units on the axes) as PNG, SVG and an HTML page Chromium loads cleanly."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from rovo.logs import Log, inspect_log
from rovo.report.estimate_plot import plain_difference, plot_estimate, zoom_window
from rovo.report.inspection_plot import plot_inspection

CHROMIUM = next((shutil.which(name) for name in ("chromium", "chromium-browser", "google-chrome") if shutil.which(name)), None)
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium on this machine (Debian: apt-get install -y chromium)")


def a_log(rows=1200, n=2, seed=0):
    """A jittered run with a gap and a repeated row: something for each panel of the inspection to show."""
    rng = np.random.default_rng(seed)
    t = 0.004 * np.arange(rows) + rng.uniform(-2e-5, 2e-5, rows)
    t[600:] += 0.02  # five ticks dropped
    q = np.sin(np.outer(t, 1.0 + np.arange(n))) + 1e-3 * rng.standard_normal((rows, n))
    q[801] = q[800]  # a repeated sample
    return Log(t, q, np.cos(np.outer(t, 1.0 + np.arange(n))))


def png_pixels(path):
    import matplotlib.image

    return matplotlib.image.imread(path)[..., :3]


def assert_not_blank(pixels, colours=5):
    """Pixel variance well above a blank page's, and several distinct colours (lines, fills, text)."""
    assert pixels.std() > 0.05, pixels.std()
    distinct = np.unique((pixels.reshape(-1, 3) * 15).round(), axis=0)
    assert len(distinct) >= colours, len(distinct)


def svg_texts(path):
    root = ET.parse(path).getroot()
    return root, " ".join(root.itertext())


def test_plain_difference_and_zoom_window_by_hand():
    t = np.array([0.0, 0.1, 0.3, 0.6])
    q = np.array([[0.0], [1.0], [1.0], [4.0]])
    np.testing.assert_array_equal(plain_difference(t, q)[1:, 0], [10.0, 0.0, 10.0])
    assert np.isnan(plain_difference(t, q)[0, 0])
    t = np.arange(1000) * 0.01
    v = -np.exp(-((t - 7.0) ** 2))  # fastest at 7 s
    lo, hi = zoom_window(t, v)
    assert lo < 7.0 < hi and hi - lo == pytest.approx(0.49, abs=0.011)  # 50 rows


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_the_estimate_figure_is_drawn_with_units(tmp_path, suffix):
    log = a_log()
    v = np.cos(np.outer(log.t, [1.0, 2.0])) * [1.0, 2.0]
    ranking = [("shoulder", [("kalman-ca", 0.01), ("difference", 0.3)], "kalman-ca", 0.02),  # kalman-ca unresolved
               ("elbow", [("difference", 0.2), ("kalman-ca", 0.05)], "kalman-ca", 0.001)]
    out = plot_estimate(tmp_path / f"est{suffix}", log.t, log.q, v, names=("shoulder", "elbow"),
                        method=["auto: kalman-ca", "auto: kalman-ca"],
                        log_velocity=v + 0.01, ranking=ranking)
    if suffix == ".png":
        assert_not_blank(png_pixels(out), colours=8)
        return
    root, text = svg_texts(out)
    for label in ("time (s)", "velocity (rad/s)", "estimated RMS error (mrad/s)", "shoulder", "elbow",
                  "plain difference", "the log's velocity", "fastest motion", "estimate (auto: kalman-ca)",
                  "rovo estimate --method auto", "below what the log's reference"):
        assert label in text, label
    assert len(root.findall(".//{http://www.w3.org/2000/svg}path")) > 50


@pytest.mark.parametrize("with_model", [False, True])
def test_the_inspection_figure_is_drawn_with_units(tmp_path, with_model):
    from rovo.logs.torque_residual import torque_residual

    log = a_log()
    fit = None
    model = None
    if with_model:
        import rovo.models

        model = rovo.models.load("puma560-2dof")
        fit = torque_residual(model, log).fit
    found = inspect_log(log, model, name="run.csv")
    assert found.grid.gap_rows.size == 1 and found.repeated.size == 1
    plot_inspection(tmp_path / "i.png", log, found, fit)
    assert_not_blank(png_pixels(tmp_path / "i.png"))
    plot_inspection(tmp_path / "i.svg", log, found, fit, None if with_model else "no model given")
    _, text = svg_texts(tmp_path / "i.svg")
    for label in ("sampling period (ms)", "rows (count)", "position (rad)", "time (s)", "after a gap", "repeated row"):
        assert label in text, label
    assert ("torque (N m)" in text) == with_model


def chromium_load(page, tmp_path):
    """Load ``page`` in headless Chromium: ``(console lines, rendered pixels)``."""
    shot = tmp_path / "shot.png"
    flags = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", f"--user-data-dir={tmp_path / 'profile'}"]
    env = {**os.environ, "HOME": str(tmp_path)}
    proc = subprocess.run([*flags, "--enable-logging=stderr", "--v=0", "--dump-dom", page.as_uri()], capture_output=True,
                          text=True, timeout=120, env=env)
    assert "<svg" in proc.stdout or "<p>" in proc.stdout, proc.stdout[:500]
    console = [line for line in proc.stderr.splitlines() if re.search(r"CONSOLE|Uncaught|net::ERR", line)]
    subprocess.run([*flags, "--window-size=1000,900", f"--screenshot={shot}", page.as_uri()], capture_output=True,
                   timeout=120, env=env)
    return console, png_pixels(shot)


@needs_chromium
def test_the_html_pages_load_in_headless_chromium_without_console_errors(tmp_path):
    log = a_log()
    v = np.cos(np.outer(log.t, [1.0, 2.0])) * [1.0, 2.0]
    pages = [plot_estimate(tmp_path / "est.html", log.t, log.q, v, method="kalman-ca"),
             plot_inspection(tmp_path / "insp.html", log, inspect_log(log, name="run.csv"))]
    for page in pages:
        text = page.read_text()
        assert not re.search(r"<script|<link|<img|(src|href)\s*=\s*['\"](https?:)?//", text)  # nothing to fetch
        console, pixels = chromium_load(page, tmp_path)
        assert console == [], console
        assert_not_blank(pixels)


@needs_chromium
def test_the_chromium_check_sees_a_broken_page(tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><html><body><p>x</p><script>not_defined()</script></body></html>")
    console, _ = chromium_load(bad, tmp_path)
    assert any("not_defined" in line for line in console), console
