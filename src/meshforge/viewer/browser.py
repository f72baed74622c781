"""Headless Chromium for screenshots of viewer pages: the tests, the benchmark and the figures use it.

Drives the system's Chromium through ChromeDriver with Selenium (``pip install selenium``;
Debian: ``apt-get install chromium chromium-driver``), with the flags that work without a GPU,
a display or a network: ``--headless --no-sandbox --disable-gpu`` (WebGL2 then runs on
SwiftShader), no first-run, background-networking, component-update or sync traffic, and a new
empty profile folder that is removed again on :meth:`Browser.close`.

>>> from meshforge.viewer.browser import Browser, available
>>> if available():
...     with Browser(size=(800, 600)) as browser:
...         browser.open("file:///tmp/spot.html")
...         png = browser.screenshot()
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Iterable
from typing import Any, cast

from ..errors import MeshError

__all__ = ["Browser", "available", "find_chromium", "CHROMIUM_FLAGS"]

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--enable-unsafe-swiftshader", "--disable-dev-shm-usage")


def find_chromium() -> tuple[str | None, str | None]:
    """(chromium, chromedriver) executables: ``$MESHFORGE_CHROMIUM`` / ``$MESHFORGE_CHROMEDRIVER`` or the PATH."""
    chromium = os.environ.get("MESHFORGE_CHROMIUM") or next(
        (p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
    driver = os.environ.get("MESHFORGE_CHROMEDRIVER") or shutil.which("chromedriver")
    return chromium, driver


def available() -> bool:
    """True when Chromium, ChromeDriver and Selenium are all there."""
    chromium, driver = find_chromium()
    try:
        import selenium  # noqa: F401
    except ImportError:
        return False
    return chromium is not None and driver is not None


class Browser:
    """One headless Chromium window of ``size`` CSS pixels (device scale 1)."""

    def __init__(self, *, size: tuple[int, int] = (1024, 768)) -> None:
        chromium, driver = find_chromium()
        if chromium is None or driver is None:
            raise MeshError("headless screenshots need Chromium and ChromeDriver "
                            "(Debian: apt-get install chromium chromium-driver)")
        try:
            from selenium import webdriver
            from selenium.webdriver.chrome.service import Service
        except ImportError:
            raise MeshError("headless screenshots need Selenium (pip install selenium)") from None
        self.profile = tempfile.mkdtemp(prefix="meshforge-chromium-")
        options = webdriver.ChromeOptions()
        options.binary_location = chromium
        for flag in CHROMIUM_FLAGS:
            options.add_argument(flag)
        options.add_argument(f"--user-data-dir={self.profile}")
        options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        try:
            self.driver = webdriver.Chrome(options=options, service=Service(driver))
        except Exception:
            shutil.rmtree(self.profile, ignore_errors=True)
            raise
        self.resize(size)

    def resize(self, size: Iterable[int]) -> None:
        width, height = (int(v) for v in size)
        self.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                                    {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})

    def open(self, url: str, *, timeout: float = 120.0) -> dict[str, float]:
        """Load ``url`` and wait until a viewer page has drawn its first frame; returns its timings."""
        self.driver.get(url)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            state = self.driver.execute_script("return document.documentElement.dataset.state")
            if state == "ready":
                return cast("dict[str, float]",  # JavaScript's value: Any to selenium
                            self.driver.execute_script("return window.meshforge.timings"))
            if state == "error":
                message = self.driver.execute_script("return document.getElementById('mf-error').textContent")
                raise MeshError(f"the viewer page failed: {message}")
            time.sleep(0.05)
        raise MeshError(f"the viewer page did not draw within {timeout:.0f} s")

    def run(self, script: str, *args: object) -> Any:  # whatever the script returns
        """Run JavaScript in the page (``return …`` gives a value back)."""
        return self.driver.execute_script(script, *args)

    def wait_frame(self) -> None:
        """Draw the page once more and wait for it (after a change of its state)."""
        self.driver.execute_async_script(
            "const done = arguments[arguments.length - 1], viewer = window.meshforge.viewer;"
            "const start = viewer.frames; viewer.request();"
            "const check = () => viewer.frames > start && !viewer.pending ? done() : requestAnimationFrame(check);"
            "check();")

    def screenshot(self) -> bytes:
        """The window as PNG bytes."""
        return self.driver.get_screenshot_as_png()

    def console(self) -> list[dict[str, Any]]:
        """Console messages since the last call (``level`` "SEVERE" for errors)."""
        return cast("list[dict[str, Any]]", self.driver.get_log("browser"))  # type: ignore[no-untyped-call]

    def close(self) -> None:
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
