"""The report pages as a user's browser shows them: headless Chromium (Debian's chromium and
chromium-driver, driven by python3-selenium) opens the reports index and every page it links.

A page passes when it has no missing image, no broken link and no console error; when every
table has a header row and states its units (a table of names and hashes, class "text", has none
to state); when the main tables are there by their ids; and
when nothing is wider than a 1280 px viewport. The reports are made here, by the CLI, from the
bundled records: a decay and a forced fit, their pages, a regenerated set, its verification and
a small study, a design and a fleet page from a registry."""
import json
import os
import pathlib
import re
import shutil
import subprocess
import urllib.parse

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service

SRC = pathlib.Path(os.environ["UICFIT_SOURCE_DIR"])
BIN = os.environ["UICFIT_BINARY"]
WIDTH = 1280
# What states a unit: a bracketed unit in a header, a unit column, or a unit beside the values.
UNIT = re.compile(r"\[[^\]]+\]|\bunit\b|\b(N/m|N s/m|kN|N|mm|µm|m|J|Hz|s|kg|km/h|m/s\^?2?|rad|%)\b")


def run(*args, cwd):
    subprocess.run([BIN, *map(str, args)], cwd=cwd, check=True, capture_output=True, timeout=600)


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    work = tmp_path_factory.mktemp("pages")
    for d in ("measurements", "params"):
        shutil.copytree(SRC / d, work / d)
    run("fit", "measurements/lat-empty-decay-01.csv", "measurements/lat-empty-forced-01.csv", "--out", "fits",
        "--quiet", "--starts", "4", cwd=work)
    run("regen", "--base", "params/hbbills311-empty.toml", "--fit", "fits/lat-empty-decay-01.json",
        "--out", "fits/empty-fitted.toml", "--report", "reports", cwd=work)
    run("verify", "--params", "fits/empty-fitted.toml", "--report", "reports", "--measurement",
        "measurements/lat-empty-decay-01.csv", cwd=work)
    (work / "study.toml").write_text(
        '[study]\nname = "pages"\nbase = "fits/empty-fitted.toml"\nsamples = 3\nseed = 1\nservice_speed = 100\n\n'
        '[[input]]\nfit = "fits/lat-empty-decay-01.json"\n\n'
        '[outputs]\ncritical_speed = "none"\nnominal_speed = 100\nnominal_duration = 3\nnominal_settle = 1\n')
    run("study", "study.toml", "--out", "reports/study-pages", cwd=work)
    run("design", "--link", "fits/lat-empty-decay-01.json", "--decay", "48@8", "--decay", "10@8", "--decay", "1@8",
        "--target", "T0=1%", "--out", "reports/design-pages", cwd=work)
    run("registry", "init", "fleet.db", cwd=work)
    for date in ("2024-11-03", "2026-11-03"):
        run("registry", "add", "fleet.db", "fits/lat-empty-decay-01.json", "--wagon", "31 80 2744 123-3", "--position", "2R",
            "--date", date, cwd=work)
    run("registry", "page", "fleet.db", "--out", "reports", cwd=work)
    run("report", "fits/lat-empty-decay-01.json", "fits/lat-empty-forced-01.json", "--out", "reports", cwd=work)
    return work / "reports"


@pytest.fixture(scope="module")
def browser():
    o = webdriver.ChromeOptions()
    o.binary_location = shutil.which("chromium")
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", f"--window-size={WIDTH},1000"):
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=o)
    d.set_window_size(WIDTH, 1000)
    yield d
    d.quit()


def linked_pages(index):
    text = index.read_text()
    pages = []
    for href in re.findall(r'href="([^"#]+)"', text):
        target = (index.parent / urllib.parse.unquote(href)).resolve()
        if target.suffix == ".html":
            pages.append(target)
    return pages


def problems(browser, page):
    """What is wrong with one page as the browser shows it (empty: nothing)."""
    browser.get_log("browser")  # the previous page's messages
    browser.get(page.as_uri())
    out = []
    for e in browser.get_log("browser"):
        if e["level"] == "SEVERE":
            out.append(f"console error: {e['message']}")
    for src in browser.execute_script(
            "return Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"):
        out.append(f"missing image: {src}")
    for href in browser.execute_script("return Array.from(document.links).map(a => a.href)"):
        u = urllib.parse.urlparse(href)
        if u.scheme == "file" and not pathlib.Path(urllib.parse.unquote(u.path)).exists():
            out.append(f"broken link: {href}")
    tables = browser.execute_script("""
        return Array.from(document.querySelectorAll('table')).map(t => ({
          id: t.id, header: t.rows.length > 0 && t.rows[0].querySelectorAll('th').length > 0,
          quantities: !t.classList.contains('text'), text: t.innerText}))""")
    for i, t in enumerate(tables):
        name = t["id"] or f"table {i + 1}"
        if not t["header"]:
            out.append(f"{name}: no header row")
        if t["quantities"] and not UNIT.search(t["text"]):  # class=text: names and hashes, no quantities
            out.append(f"{name}: no units")
    wide = browser.execute_script(f"""
        const w = {WIDTH};
        return Array.from(document.querySelectorAll('body *'))
          .filter(e => e.getBoundingClientRect().right > w + 1)
          .map(e => e.tagName + (e.id ? '#' + e.id : '') + ' ' + Math.round(e.getBoundingClientRect().right) + ' px')
          .slice(0, 5)""")
    out += [f"wider than {WIDTH} px: {w}" for w in wide]
    return out


def table_ids(browser):
    return set(browser.execute_script("return Array.from(document.querySelectorAll('table[id]')).map(t => t.id)"))


def test_index_and_every_linked_page_render_cleanly(reports, browser):
    index = reports / "index.html"
    pages = linked_pages(index)
    assert len(pages) >= 6, pages  # two fits, regen, verify, study, design
    report = {str(p.relative_to(reports)): problems(browser, p) for p in [index, *pages]}
    bad = {k: v for k, v in report.items() if v}
    assert not bad, json.dumps(bad, indent=1)


def test_the_main_tables_are_there(reports, browser):
    expect = {
        "index.html": {"fits"},
        "lat-empty-decay-01/index.html": {"parameters", "diagnostics", "compare-lat-empty-decay-01"},
        "lat-empty-forced-01/index.html": {"parameters", "diagnostics", "compare-lat-empty-forced-01"},
        "regen-empty-fitted/index.html": {"changes"},
        "verify-empty-fitted-lat-empty-decay-01/index.html": {"compare-lat-empty-decay-01"},
        "study-pages/index.html": {"study-outputs"},
        "design-pages/index.html": {"candidates", "loops"},
        "fleet/index.html": {"fleet"},
    }
    for page, ids in expect.items():
        browser.get((reports / page).as_uri())
        assert ids <= table_ids(browser), (page, table_ids(browser))
