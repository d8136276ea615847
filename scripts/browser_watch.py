"""Opens a vtt web-viewer page in headless Chromium and watches the recording stream arrive.

Usage: python browser_watch.py URL SCREENSHOT.png [--settle S] [--min-bytes N] [--timeout S]

URL is the page `vtt launch ... --viewer web` prints ("viz: open URL in a browser"). The
browser is Debian's Chromium (/usr/bin/chromium, or $CHROMIUM), driven by Playwright
(`pip install playwright`; no browser download needed). Every byte the page receives from the
recording's gRPC server (the host in the page's `url=` parameter) is counted through the
DevTools protocol. The script waits until bytes have arrived and then stopped arriving for
`--settle` seconds (or, with `--min-bytes`, until that many have arrived, then `--settle`
seconds more for the page to draw), takes a screenshot, and prints one JSON line:

  {"grpc_bytes": N, "grpc_requests": [...], "first_byte_s": T, "seconds": T}

It exits 1 when no byte arrived within `--timeout` seconds.
"""

import argparse
import json
import os
import sys
import time
from urllib.parse import parse_qs, urlparse

from playwright.sync_api import sync_playwright


def grpc_origin(page_url: str) -> str:
    """host:port of the gRPC server named in the page's `url=` query parameter."""
    target = parse_qs(urlparse(page_url).query)["url"][0]
    return urlparse(target.replace("rerun+http", "http", 1)).netloc


def watch(url: str, screenshot: str, settle: float, min_bytes: int, timeout: float) -> dict:
    origin = grpc_origin(url)
    seen = {"bytes": 0, "requests": {}, "first": None, "last": None}
    t0 = time.monotonic()
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=os.environ.get("CHROMIUM", "/usr/bin/chromium"),
            args=["--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader"],
        )
        page = browser.new_page(viewport={"width": 1400, "height": 900})
        cdp = page.context.new_cdp_session(page)
        cdp.send("Network.enable")

        def on_request(e):
            if origin in e["request"]["url"]:
                seen["requests"][e["requestId"]] = e["request"]["url"]

        def on_data(e):
            if e["requestId"] in seen["requests"]:
                now = time.monotonic() - t0
                seen["bytes"] += e["dataLength"]
                seen["first"] = seen["first"] if seen["first"] is not None else now
                seen["last"] = now

        cdp.on("Network.requestWillBeSent", on_request)
        cdp.on("Network.dataReceived", on_data)
        page.goto(url)
        while time.monotonic() - t0 < timeout:
            page.wait_for_timeout(250)
            now = time.monotonic() - t0
            if seen["last"] is not None and now - seen["last"] > settle:
                break
            if min_bytes and seen["bytes"] >= min_bytes:
                page.wait_for_timeout(settle * 1000)
                break
        page.screenshot(path=screenshot)
        browser.close()
    return {
        "grpc_bytes": seen["bytes"],
        "grpc_requests": sorted(set(seen["requests"].values())),
        "first_byte_s": seen["first"],
        "seconds": time.monotonic() - t0,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("url")
    ap.add_argument("screenshot")
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("--min-bytes", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=90.0)
    a = ap.parse_args()
    result = watch(a.url, a.screenshot, a.settle, a.min_bytes, a.timeout)
    print(json.dumps(result))
    return 0 if result["grpc_bytes"] > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
