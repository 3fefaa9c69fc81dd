#!/usr/bin/python3
"""Opens one page in headless Chromium and prints what a reader's browser saw, as one JSON object.

Run with Debian's /usr/bin/python3 (python3-selenium, chromium, chromium-driver; scripts/setup.sh
installs them). The tests assert on the JSON; this script only reports, so that one failing check
does not hide the others. Exit 0 when the page loaded (console errors included in the report),
2 with one line on stderr when the browser could not start, the page did not load or the
--wait-until condition did not become true in time.
"""
import argparse
import json
import os
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request

from selenium import webdriver
from selenium.common.exceptions import WebDriverException
from selenium.webdriver.chrome.service import Service

IMAGES_JS = """
return Array.from(document.images).map(function (im) {
  return {src: im.getAttribute('src'), complete: im.complete,
          naturalWidth: im.naturalWidth, naturalHeight: im.naturalHeight};
});
"""


def parse_arguments():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--url", required=True)
    p.add_argument("--width", type=int, default=1280)
    p.add_argument("--height", type=int, default=900)
    p.add_argument("--wait-until", help="JS expression; waits until it is truthy")
    p.add_argument("--timeout-s", type=float, default=20.0)
    p.add_argument("--sample", help="JS expression evaluated --samples times")
    p.add_argument("--samples", type=int, default=0)
    p.add_argument("--interval-ms", type=int, default=500)
    p.add_argument("--eval", action="append", default=[], help="JS expression, after the wait")
    p.add_argument("--screenshot", help="PNG file of the viewport, after the evals")
    p.add_argument("--chromium", default="/usr/bin/chromium")
    p.add_argument("--chromedriver", default="/usr/bin/chromedriver")
    return p.parse_args()


def start_browser(args, profile_dir):
    options = webdriver.ChromeOptions()
    options.binary_location = args.chromium
    # The flags a root CI machine with a closed network needs: no sandbox (root), no GPU, and no
    # background connections, which this network refuses many at a time.
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
                 "--allow-file-access-from-files", f"--user-data-dir={profile_dir}",
                 f"--window-size={args.width},{args.height}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(executable_path=args.chromedriver), options=options)


def reachable(url, timeout_s):
    """Whether the page exists, as its own request tells: Chromium shows an error page for a
    refused connection or a missing file without raising, so the probe asks first."""
    parts = urllib.parse.urlparse(url)
    if parts.scheme == "file":
        path = urllib.parse.unquote(parts.path)
        return (True, None) if os.path.isfile(path) else (False, f"no file {path}")
    try:
        with urllib.request.urlopen(url, timeout=timeout_s) as response:
            return True, response.status
    except urllib.error.HTTPError as error:
        return True, error.code
    except (urllib.error.URLError, OSError) as error:
        return False, str(getattr(error, "reason", error))


def evaluate(driver, expression):
    return driver.execute_script("return (" + expression + ");")


def main():
    args = parse_arguments()
    report = {"url": args.url}
    ok, status = reachable(args.url, args.timeout_s)
    if not ok:
        print(f"browser_probe: {args.url} did not load: {status}", file=sys.stderr)
        return 2
    report["http_status"] = status
    with tempfile.TemporaryDirectory(prefix="browser-probe-") as profile_dir:
        try:
            driver = start_browser(args, profile_dir)
        except WebDriverException as error:
            print(f"browser_probe: chromium did not start: {error.msg}", file=sys.stderr)
            return 2
        try:
            driver.set_page_load_timeout(args.timeout_s)
            try:
                driver.get(args.url)
            except WebDriverException as error:
                print(f"browser_probe: {args.url} did not load: {error.msg}", file=sys.stderr)
                return 2
            report["waited"] = True
            if args.wait_until:
                deadline = time.monotonic() + args.timeout_s
                while not evaluate(driver, args.wait_until):
                    if time.monotonic() > deadline:
                        print(f"browser_probe: '{args.wait_until}' stayed false for "
                              f"{args.timeout_s} s on {args.url}", file=sys.stderr)
                        return 2
                    time.sleep(0.1)
            samples = []
            for i in range(args.samples if args.sample else 0):
                if i > 0:
                    time.sleep(args.interval_ms / 1000.0)
                samples.append(evaluate(driver, args.sample))
            report["samples"] = samples
            report["eval"] = [evaluate(driver, e) for e in args.eval]
            report["title"] = driver.title
            report["images"] = driver.execute_script(IMAGES_JS)
            if args.screenshot:
                driver.save_screenshot(args.screenshot)
            console = [{"level": entry.get("level", ""), "message": entry.get("message", "")}
                       for entry in driver.get_log("browser")]
            report["console"] = console
            report["console_errors"] = [c["message"] for c in console if c["level"] == "SEVERE"]
        except WebDriverException as error:
            print(f"browser_probe: {args.url}: {error.msg}", file=sys.stderr)
            return 2
        finally:
            driver.quit()
    json.dump(report, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
