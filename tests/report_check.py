#!/usr/bin/python3
"""Open a luxpaint report (DIR/index.html) in headless Chromium through Selenium and check
it: every image loads (no missing resource, no console error), and every grid figure on
the page (each grid's table, and what the look gives to each grid target of --targets)
equals, character for character, what `luxpaint measure --grid` printed.
Usage: report_check.py DIR MEASURE.txt LOOK.ini
Prints one line per failed check and closes with "N passed, N failed, N skipped"."""
import os
import sys
import tempfile

passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("check failed: " + what, file=sys.stderr)


def measure_blocks(path):
    """{grid: {key: value}} from measure --grid's stdout."""
    out, cur = {}, None
    for line in open(path):
        k, _, v = line.strip().partition(" ")
        if k == "grid":
            cur = out.setdefault(v, {})
        elif cur is not None and k in ("points", "em_lux", "emin_lux", "emax_lux", "u0", "ud"):
            cur[k] = v
    return out


def main():
    rdir, measured, look = sys.argv[1], sys.argv[2], sys.argv[3]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        from selenium.webdriver.common.by import By
    except ImportError as e:
        print("report_check: skipped: no selenium (%s)" % e, file=sys.stderr)
        print("0 passed, 0 failed, 1 skipped")
        return 0
    chromium = "/usr/bin/chromium"
    driver_bin = "/usr/bin/chromedriver"
    if not (os.access(chromium, os.X_OK) and os.access(driver_bin, os.X_OK)):
        print("report_check: skipped: no chromium / chromedriver", file=sys.stderr)
        print("0 passed, 0 failed, 1 skipped")
        return 0
    profile = tempfile.mkdtemp(prefix="lux-chromium-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
              "--disable-component-update", "--no-first-run", "--proxy-server=127.0.0.1:9",
              "--proxy-bypass-list=127.0.0.1;localhost", "--user-data-dir=" + profile):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    drv = webdriver.Chrome(service=Service(driver_bin), options=opts)
    try:
        drv.get("file://" + os.path.abspath(os.path.join(rdir, "index.html")))
        imgs = drv.find_elements(By.TAG_NAME, "img")
        check(len(imgs) >= 1, "the report has no images")
        for im in imgs:
            ok = drv.execute_script("return arguments[0].complete && arguments[0].naturalWidth > 0", im)
            check(ok, "image %s did not load" % im.get_attribute("src"))
        # every resource the page asked for is a local file that exists
        urls = drv.execute_script(
            "return performance.getEntriesByType('resource').map(e => e.name)")
        for u in urls:
            check(u.startswith("file://") and os.path.exists(u[7:]), "resource %s missing" % u)
        errors = [e for e in drv.get_log("browser") if e.get("level") == "SEVERE"]
        check(not errors, "console errors: %s" % errors)
        # grid figures: the page's text equals measure --grid's
        want = measure_blocks(measured)
        secs = drv.find_elements(By.CSS_SELECTOR, "section.grid")
        check(len(secs) == len(want) and len(want) > 0,
              "%d grid sections on the page, measure printed %d" % (len(secs), len(want)))
        for s in secs:
            name = s.get_attribute("data-grid")
            check(name in want, "grid %s is not in measure's output" % name)
            for k, v in want.get(name, {}).items():
                got = s.find_element(By.CSS_SELECTOR, "[data-key='%s']" % k).text.strip()
                check(got == v, "grid %s %s: page %r, measure %r" % (name, k, got, v))
        # levels in the schedule equal the look's
        levels, sec = {}, "look"
        for line in open(look):
            if line.strip().startswith("["):
                sec = line.strip().strip("[]").strip()
                continue
            k, eq, v = line.partition("=")
            if eq and sec == "look":
                levels[k.strip()] = float(v)
        for row in drv.find_elements(By.CSS_SELECTOR, "tr[data-luminaire]"):
            n = row.get_attribute("data-luminaire")
            lv = float(row.find_element(By.CSS_SELECTOR, "[data-key='level']").text)
            check(abs(lv - levels.get(n, 0.0)) <= 1e-6, "luminaire %s level %g" % (n, lv))
        hook = drv.find_elements(By.ID, "targets-hook") + drv.find_elements(By.ID, "targets-table")
        evald = drv.find_elements(By.ID, "targets-eval")
        check(len(hook) == 1 or len(evald) == 1,
              "the targets section is neither a table nor the labelled hook")
        # --targets: what the look gives on a grid equals measure --grid's figure
        figure = {"illuminance": "em_lux", "min": "emin_lux", "max": "emax_lux",
                  "uniformity": "u0"}
        for row in drv.find_elements(By.CSS_SELECTOR, "#targets-eval tr[data-target]"):
            on = row.find_elements(By.TAG_NAME, "td")[1].text.strip()
            if not on.startswith("grid "):
                continue
            g, kind = on[5:], row.get_attribute("data-kind")
            got = row.find_element(By.CSS_SELECTOR, "[data-key='gives']").text.strip()
            v = want.get(g, {}).get(figure.get(kind, ""), None)
            check(got == v, "target %s (%s on grid %s): page %r, measure %r" %
                  (row.get_attribute("data-target"), kind, g, got, v))
    finally:
        drv.quit()
    print("%d passed, %d failed, 0 skipped" % (passed, failed))
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
