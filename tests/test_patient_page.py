"""The patient page, opened in a real browser (headless Chromium driven by Selenium).

Where no Chromium and ChromeDriver are installed the browser tests are skipped with that
reason (pytest -ra lists it); under CI (``CI`` set) they fail instead, since ``.ci/run``
installs them.
"""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from fluidrod.apps.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    folder = tmp_path_factory.mktemp("patient")
    args = ["design", "escude-A9.23", "--scale", "1", "--advice", "--perturbations", "100"]
    assert main([*args, "--out", str(folder / "d"), "--json"]) == 0
    return folder / "d" / "patient.html"


def test_page_is_self_contained_and_holds_the_schedule(page):
    text = page.read_text(encoding="utf-8")
    # nothing fetched from elsewhere: no external scripts, styles, images or fonts
    for needle in ("http://", "https://", "src=", "<link"):
        assert needle not in text.replace("http://www.w3.org/2000/svg", "")
    start = text.index('id="fluidrod-data">') + len('id="fluidrod-data">')
    data = json.loads(text[start : text.index("</script>", start)])
    schedule = json.loads((page.parent / "plan.json").read_text())["design_summary"]
    assert [s["pressure_bar"] for s in data["steps"]] == pytest.approx(
        schedule["pressures_bar"], rel=1e-9
    )
    assert data["advice"]["limiting"] in ("modulus", "pressure", "stylet", "radius", "walls")
    assert text.count("<tr>") == len(data["steps"]) + 1


def _browser():
    if not (CHROMIUM and CHROMEDRIVER):
        reason = "no Chromium/ChromeDriver on this machine (apt install chromium chromium-driver)"
        if os.environ.get("CI"):
            pytest.fail(reason + "; .ci/run installs them")
        pytest.skip(reason)
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--window-size=1200,1600",
    ):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def _open_and_step(driver, path: Path, shot: Path) -> tuple[str, str]:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    driver.get(path.resolve().as_uri())
    readout = driver.find_element(By.ID, "readout")
    carrier = driver.find_element(By.ID, "carrier")
    last_text, last_path = readout.text, carrier.get_attribute("d")
    assert last_text.startswith("Step 10 of 10")
    slider = driver.find_element(By.ID, "step")
    slider.send_keys(Keys.HOME)  # the first step
    first_text, first_path = readout.text, carrier.get_attribute("d")
    assert first_text.startswith("Step 1 of 10") and first_text != last_text
    assert first_path != last_path
    rows = driver.find_elements(By.CSS_SELECTOR, "#schedule tbody tr")
    assert "current" in rows[0].get_attribute("class")
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []
    driver.save_screenshot(str(shot))
    import matplotlib.image

    image = matplotlib.image.imread(str(shot))
    assert image.shape[0] > 100 and float(np.std(image[..., :3])) > 0.05  # not blank
    return first_text, last_text


def test_page_in_chromium(page, tmp_path):
    driver = _browser()
    try:
        first, last = _open_and_step(driver, page, tmp_path / "page.png")
    finally:
        driver.quit()
    assert "bar" in first and "P(clear)" in last


def test_3d_page_in_chromium(tmp_path):
    from test_lumen import MEAN

    assert main(["cochlea", "import", str(MEAN), "--out", str(tmp_path / "mean.toml")]) == 0
    out = tmp_path / "d"
    assert (
        main(
            [
                "design",
                str(tmp_path / "mean.toml"),
                "--scale",
                "1",
                "--perturbations",
                "50",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    page = out / "patient.html"
    text = page.read_text(encoding="utf-8")
    assert 'id="view3d"' in text
    driver = _browser()
    try:
        _, last = _open_and_step(driver, page, tmp_path / "page3d.png")
    finally:
        driver.quit()
    assert "in 3D" in last


def test_cli_report_of_a_design_file(page, tmp_path, capsys):
    capsys.readouterr()
    out = tmp_path / "r"
    code = main(
        [
            "report",
            str(page.parent / "design.toml"),
            "--perturbations",
            "100",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["files"]) == {"patient.html", "schedule.csv", "schedule.pdf"}
    manifest = json.loads((out / "manifest.json").read_text())
    assert "patient.html" in manifest["files"]
    # the same plan as the design's: the pressures of its schedule
    design_rows = (page.parent / "schedule.csv").read_text().splitlines()
    report_rows = (out / "schedule.csv").read_text().splitlines()
    pressure = design_rows[0].split(",").index("pressure_bar")
    assert [r.split(",")[pressure] for r in report_rows] == [
        r.split(",")[pressure] for r in design_rows
    ]
    assert main(["report", "paper-curved"]) == 2  # --out is required


def test_text_from_files_is_shown_as_text(tmp_path, capsys):
    """A design or anatomy named like markup (files travel between labs) is escaped on the
    page: no tag of it reaches the HTML, and the data still reads back."""
    evil = "<script>alert(1)</script><img src=x onerror=alert(2)>"
    out = tmp_path / "d"
    args = ["design", "escude-A9.23", "--scale", "1", "--perturbations", "20", "--name", evil]
    assert main([*args, "--out", str(out)]) == 0
    capsys.readouterr()
    text = (out / "patient.html").read_text(encoding="utf-8")
    assert "<script>alert" not in text and "<img" not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    start = text.index('id="fluidrod-data">') + len('id="fluidrod-data">')
    data = json.loads(text[start : text.index("</script>", start)])
    assert data["carrier"]["name"] == evil
