"""The pages in a real browser: headless Chromium (Debian's `chromium` and `chromium-driver`,
driven by selenium through chromedriver) opens a recorded run's page and a bench's page from
disk.  Neither logs a console error (a script the page's policy blocked, a file not found, a
video it cannot decode); every video loads its metadata and one plays; every image shows; the
trial table sorts.  Each page's screenshot goes into the test's folder, or into docs/img
(report-run.png, report-bench.png) with CPSDSL_SCREENSHOTS=1.

Skipped, saying what is missing, where no browser is installed; .ci/run installs one.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import pytest

from cpsdsl.cli import main
from cpsdsl.pages import write_run_page
from conftest import ROOT
from test_pages import burner_run, record_stand_in

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
pytestmark = [pytest.mark.physics,
              pytest.mark.skipif(not (CHROMIUM and CHROMEDRIVER),
                                 reason="no headless browser: apt-get install chromium chromium-driver")]
webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed: pip install 'cpsdsl[test]'")
SHOTS = ROOT / "docs" / "img" if os.environ.get("CPSDSL_SCREENSHOTS") == "1" else None
WIDTH, HEIGHT = 1280, 1800


@pytest.fixture(scope="module")
def browser():
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="cpsdsl-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    # as root, with the network closed: no sandbox, no GPU, nothing fetched, a fresh profile
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", "--autoplay-policy=no-user-gesture-required", f"--user-data-dir={profile}",
                 f"--window-size={WIDTH},{HEIGHT}", "--hide-scrollbars"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=options, service=Service(CHROMEDRIVER))  # no driver fetched: this one
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def open_page(driver, page: Path) -> list[dict]:
    """Load the page from disk; the console's errors while it loaded (and any before, now cleared)."""
    driver.get_log("browser")
    driver.get(page.resolve().as_uri())
    wait(driver, "return document.readyState === 'complete'")
    return errors(driver)


def errors(driver) -> list[dict]:
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def wait(driver, script: str, seconds: float = 15.0):
    """Poll a script until it returns something true; that value."""
    end = time.monotonic() + seconds
    while True:
        value = driver.execute_script(script)
        if value or time.monotonic() > end:
            assert value, f"still false after {seconds} s: {script}"
            return value
        time.sleep(0.1)


def screenshot(driver, name: str, tmp_path: Path) -> None:
    path = (SHOTS or tmp_path) / name
    driver.execute_script("window.scrollTo(0, 0)")
    assert driver.save_screenshot(str(path)) and path.stat().st_size > 10_000


def test_the_run_page_loads_and_its_videos_play(browser, tmp_path):
    import cpsdsl
    from cpsdsl.sim.render import render

    iio = pytest.importorskip("imageio.v2", reason="imageio is not installed: pip install 'cpsdsl[test]'")
    run = burner_run(tmp_path / "burner")
    scene = render(cpsdsl.load(ROOT / "scenarios" / "burner.cps").world("needs_button"), tmp_path / "scene.png", 320, 240)
    clips = record_stand_in(run, iio.imread(scene)[..., :3])  # stills of the scene: the page, not the recording
    assert open_page(browser, write_run_page(run)) == []
    n = browser.execute_script("return document.querySelectorAll('video').length")
    assert n == len(clips)
    wait(browser, "return Array.from(document.querySelectorAll('video')).every(v => v.readyState >= 1)")
    assert browser.execute_script("return Array.from(document.querySelectorAll('video'))"
                                  ".map(v => [v.videoWidth, v.videoHeight, v.error])") == [[320, 240, None]] * n
    posters = browser.execute_async_script("""
        const done = arguments[arguments.length - 1];
        Promise.all(Array.from(document.querySelectorAll('video')).map(v => new Promise(ok => {
            const img = new Image(); img.onload = () => ok(img.naturalWidth); img.onerror = () => ok(0);
            img.src = v.poster;
        }))).then(done);""")
    assert posters == [320] * n
    browser.execute_script("const v = document.querySelector('video'); v.muted = true; v.play()")
    wait(browser, "const v = document.querySelector('video'); return !v.paused && v.currentTime > 0")
    assert errors(browser) == []


def test_the_bench_page_loads_shows_its_figures_and_sorts(browser, tmp_path, capsys):
    bench = tmp_path / "results"
    bench.mkdir()
    shutil.copy(ROOT / "docs" / "results" / "trials.jsonl", bench)  # the paper's experiments, as measured
    assert main(["report", str(bench)]) == 0
    assert open_page(browser, bench / "report.html") == []
    widths = browser.execute_script("return Array.from(document.images).map(i => i.complete && i.naturalWidth)")
    assert len(widths) == 2 and all(w > 100 for w in widths)
    column = ("const t = document.querySelector('table.sortable'); "
              "const i = Array.from(t.tHead.rows[0].cells).findIndex(c => c.textContent === 'NOE'); "
              "return Array.from(t.tBodies[0].rows).map(r => parseFloat(r.cells[i].textContent));")
    before = browser.execute_script(column)
    browser.find_element("xpath", "//table[@class='sortable']//th[text()='NOE']").click()
    assert browser.execute_script(column) == sorted(before)  # the page's script ran: its policy lets it
    browser.find_element("xpath", "//table[@class='sortable']//th[text()='NOE']").click()
    assert browser.execute_script(column) == sorted(before, reverse=True)
    assert errors(browser) == []
    screenshot(browser, "report-bench.png", tmp_path)


def test_a_recorded_run_page_plays_its_own_clips(browser, tmp_path):
    """End to end: `cpsdsl run --record --report` (heavy cover, small clips to keep it quick),
    and the page it writes plays the run's own videos at their episodes and variants."""
    import json

    pytest.importorskip("imageio_ffmpeg", reason="imageio-ffmpeg is not installed: pip install 'cpsdsl[test]'")
    out = tmp_path / "heavy"
    assert main(["run", str(ROOT / "scenarios" / "heavy_cover.cps"), "--seed", "0", "--record", "--fps", "2",
                 "--size", "320x240", "--report", "--out", str(out)]) == 0
    clips = json.loads((out / "media" / "index.json").read_text())["clips"]
    assert {c["kind"] for c in clips} == {"episode", "variant"}
    assert open_page(browser, out / "report.html") == []
    assert browser.execute_script("return document.querySelectorAll('video').length") == len(clips)
    wait(browser, "return Array.from(document.querySelectorAll('video')).every(v => v.readyState >= 1)")
    assert browser.execute_script("return Array.from(document.querySelectorAll('video'))"
                                  ".map(v => [v.videoWidth, v.videoHeight, v.error])") == [[320, 240, None]] * len(clips)
    browser.execute_script("const v = document.querySelector('video'); v.muted = true; v.play()")
    wait(browser, "const v = document.querySelector('video'); return !v.paused && v.currentTime > 0")
    assert errors(browser) == []
    screenshot(browser, "report-run.png", tmp_path)  # the docs' picture: a real run's own clips
