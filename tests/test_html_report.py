"""report.html: one self-contained page, escaped input names, and (in a real headless browser) it works.

The browser test runs Debian's chromium through Selenium; it skips, saying
how to install them, when selenium, chromium or chromedriver is missing.
"""

from __future__ import annotations

import base64
import json
import math
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

import contactnet as cn
from contactnet._html import recording_warnings
from contactnet._report import SUMMARY_LABELS, build_report, write_report
from contactnet.cli import main

EVIL = "<img onerror=alert(1)>"
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
INSTALL = "apt-get install chromium chromium-driver; pip install 'selenium>=4'"


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    """``contactnet analyze`` on the bundled 2-D LAMMPS sample, its contact dump renamed to an HTML tag."""
    tmp = tmp_path_factory.mktemp("html")
    sample = cn.datasets.path("lammps-compress-2d").parent
    dump = tmp / f"{EVIL}.dump"
    shutil.copy(sample / "contacts2d.dump", dump)
    for f in ("particles2d.dump", "in.compress2d"):
        shutil.copy(sample / f, tmp / f)
    out = tmp / "report"
    assert (
        main(
            [
                "analyze",
                str(dump),
                "--particles",
                str(tmp / "particles2d.dump"),
                "--input-script",
                str(tmp / "in.compress2d"),
                "--walls",
                "types:2",
                "-o",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    return out


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.tags, self.scripts = [], [], 0

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "img":
            self.imgs.append(dict(attrs))
        self.scripts += tag == "script"


def test_page_parses_embeds_every_figure_and_escapes_input_names(report_dir):
    text = (report_dir / "report.html").read_text(encoding="utf-8")
    page = _Page()
    page.feed(text)
    page.close()
    pngs = sorted(p.name for p in report_dir.glob("*.png"))
    assert len(page.imgs) == len(pngs) == 8  # one img per figure, and no img from the file name
    assert sorted(i["data-file"] for i in page.imgs) == pngs
    for img in page.imgs:  # embedded, byte for byte: the page needs nothing beside it
        head, data = img["src"].split(",", 1)
        assert head == "data:image/png;base64"
        assert base64.b64decode(data) == (report_dir / img["data-file"]).read_bytes()
    assert EVIL not in text and "&lt;img onerror=alert(1)&gt;" in text
    assert (
        page.scripts == 1
        and "<script src" not in text
        and "http://" not in text
        and "https://" not in text
    )
    # the estimates, the methods and the run's parameters are on the page
    summary = json.loads((report_dir / "summary.json").read_text())
    for label in SUMMARY_LABELS.values():
        assert label.replace("<", "&lt;").replace(">", "&gt;") in text
    assert summary["r_c_method"] in text and 'id="p-walls">types:2<' in text
    assert "The run raised no warning." in text


def test_warnings_of_the_run_are_on_the_page_and_still_shown(tmp_path):
    ds = cn.datasets.load(
        "lammps-settle-3d"
    )  # frame 0 has no grain contacts: left out, with a warning
    with (
        pytest.warns(cn.SkippedFramesWarning, match="frame 0") as shown,
        recording_warnings() as caught,
    ):
        rep = build_report(ds, progress=False, n_boot=20)
    assert len(caught) == len(shown) >= 1
    assert all(line.startswith("SkippedFramesWarning: ") for line in caught)
    text = (write_report(rep, tmp_path / "r", warnings=caught) / "report.html").read_text(
        encoding="utf-8"
    )
    assert 'id="warning-list"' in text and "left 1 of 5 frames out" in text


def test_pdf_only_report_still_embeds_figures(tmp_path):
    rep = build_report(cn.datasets.load("lammps-compress-2d"), progress=False, n_boot=20)
    out = write_report(rep, tmp_path / "r", formats="pdf")
    text = (out / "report.html").read_text(encoding="utf-8")
    assert text.count("data:image/png;base64,") == 8
    assert not list(out.glob("*.png")) and len(list(out.glob("*.pdf"))) == 8


def _driver():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip(f"selenium is not installed ({INSTALL})")
    for exe in (CHROMIUM, CHROMEDRIVER):
        if not Path(exe).exists():
            pytest.skip(f"{exe} is not installed ({INSTALL})")
    opts = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        opts.add_argument(arg)
    opts.binary_location = CHROMIUM
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(options=opts, service=Service(CHROMEDRIVER))


def _column(driver, table_id, col):
    return driver.execute_script(
        "return Array.from(document.getElementById(arguments[0]).tBodies[0].rows)"
        ".map(r => r.cells[arguments[1]].getAttribute('data-value'));",
        table_id,
        col,
    )


def _sorted_key(values):
    nums = [float(v) for v in values if v != ""]
    return nums, values.count("")


def test_page_in_a_headless_browser(report_dir):
    from selenium.webdriver.common.by import By

    driver = _driver()
    try:
        driver.get((report_dir / "report.html").as_uri())
        assert driver.execute_script("return document.readyState") == "complete"
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert not errors, errors

        # every figure is decoded and displayed
        imgs = driver.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight]);"
        )
        assert len(imgs) == len(list(report_dir.glob("*.png"))) == 8
        assert all(done and w > 0 and h > 0 for done, w, h in imgs), imgs
        assert all(img.is_displayed() for img in driver.find_elements(By.TAG_NAME, "img"))

        # sorting: click the header of a column not in order; ascending, then descending, missing last
        heads = driver.find_elements(By.CSS_SELECTOR, "#table-percolation thead th")
        names = [h.text for h in heads]
        col = names.index("S")
        before = _column(driver, "table-percolation", col)
        r_col = names.index("r")
        rows_before = sorted(zip(_column(driver, "table-percolation", r_col), before))
        nums, n_missing = _sorted_key(before)
        assert nums != sorted(nums), "pick a column the table does not come sorted by"
        heads[col].click()
        after = _column(driver, "table-percolation", col)
        assert [float(v) for v in after[: len(nums)]] == sorted(nums) and after.count(
            ""
        ) == n_missing
        assert heads[col].get_attribute("aria-sort") == "ascending"
        heads[col].click()
        again = _column(driver, "table-percolation", col)
        assert [float(v) for v in again[: len(nums)]] == sorted(nums, reverse=True)
        # whole rows move, not one column: each r keeps its S
        assert sorted(zip(_column(driver, "table-percolation", r_col), again)) == rows_before

        # the numbers shown are summary.json's
        summary = json.loads((report_dir / "summary.json").read_text())
        cells = driver.find_elements(By.CSS_SELECTOR, "#summary td[data-key]")
        assert [c.get_attribute("data-key") for c in cells] == list(SUMMARY_LABELS)
        for cell in cells:
            key, want = cell.get_attribute("data-key"), summary[cell.get_attribute("data-key")]
            if isinstance(want, list):
                low, high = (
                    float(cell.get_attribute("data-low")),
                    float(cell.get_attribute("data-high")),
                )
                assert [low, high] == want, key
                assert cell.text == f"[{want[0]:.4g}, {want[1]:.4g}]", key
            elif want is None:
                assert cell.get_attribute("data-value") == "" and cell.text == "n/a", key
            else:
                assert float(cell.get_attribute("data-value")) == want and math.isfinite(want), key
                assert cell.text == (f"{want:.4g}" if isinstance(want, float) else str(want)), key
        assert driver.find_element(By.ID, "frames_used").text == "176000, 180000"
        assert (
            EVIL in driver.find_element(By.ID, "source").text
        )  # shown as text, not run as markup
    finally:
        driver.quit()
