"""The README's pictures of the trainer, taken by this test so that they show what the page really does.

Two projects as ``hitab demo`` leaves them (the whole task taught; here with the scenario's own rules as the
transitions) opened as ``hitab serve P`` opens them: servo testing, the robot on its way to the ball, and
swarm-forage L4 testing on the whole field, all five top coordinators running. Each test checks the page
shows what the README says of it, then takes the picture into ``test-artifacts/web/``; with
``HITAB_SCREENSHOTS=docs/images`` it writes them there, where the README's copies live:

    HITAB_SCREENSHOTS=docs/images pytest tests/web/test_web_screenshots_browser.py

Either way the README's copy must exist and be a picture of the same size as the page taken now.
"""

from __future__ import annotations

import os
import struct
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from hitab.web.server import Trainer

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]
IMAGES = ROOT / "docs" / "images"
SIZE = {"width": 1400, "height": 900}


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    w, h = struct.unpack(">II", head[16:24])
    return w, h


def _take(page: Any, name: str, artifacts: Path) -> None:
    """Take the picture; keep it where HITAB_SCREENSHOTS says (default: the test's artifacts)."""
    where = Path(os.environ.get("HITAB_SCREENSHOTS") or artifacts)
    if not where.is_absolute():
        where = ROOT / where
    where.mkdir(parents=True, exist_ok=True)
    out = where / name
    page.screenshot(path=str(out))
    readme = IMAGES / name
    assert readme.exists(), f"the README's {readme} is missing: retake it with HITAB_SCREENSHOTS=docs/images"
    assert _png_size(readme) == _png_size(out), f"{readme} is not the page as it is now: retake it"
    assert f"docs/images/{name}" in (ROOT / "README.md").read_text(), f"the README does not show {name}"


def _open(serve: Callable[..., tuple[Trainer, str]], page: Any, project: Path, tps: float) -> Trainer:
    trainer, url = serve(None, project=project, tps=tps)
    page.set_viewport_size(SIZE)
    page.goto(url)
    page.wait_for_selector("#drive-badge:text('driving')")
    page.wait_for_selector("#mode-testing.on")
    return trainer


def test_servo_testing(serve: Callable[..., tuple[Trainer, str]], page: Any, taught: Callable[..., Path],
                       artifacts: Path) -> None:
    _open(serve, page, taught("servo"), tps=10)
    assert page.locator("#hfa-name").inner_text() == "servo"
    # The robot runs servo's learned transitions: approach_ball runs inside it, the diagram lights its state.
    page.wait_for_function("() => document.querySelector('#stack-line').textContent.includes('approach_ball')",
                           timeout=15000)
    page.click(".tab[data-tab=diagram]")
    page.wait_for_selector("#diagram svg")
    time.sleep(0.5)
    _take(page, "trainer-servo-testing.png", artifacts)


def test_the_l4_swarm(serve: Callable[..., tuple[Trainer, str]], page: Any, taught: Callable[..., Path],
                      artifacts: Path) -> None:
    _open(serve, page, taught("swarm-forage", hierarchy="L4"), tps=20)
    assert page.locator("#hfa-name").inner_text() == "supervise4"
    page.wait_for_function("() => [...document.querySelectorAll('#coordinators .chip')]"
                           ".some(c => c.textContent.startsWith('L1 ') && c.textContent.includes('control_forage'))",
                           timeout=15000)
    tops = [page.locator(f'#coordinators .chip[title="train coordinator {i} of level 4"]').inner_text().split()[-1]
            for i in range(5)]
    assert set(tops) <= {"work", "lend"}, tops
    # A few seconds of foraging: the foragers spread from home over the field.
    page.wait_for_function("() => Number(document.querySelector('#hud-tick').textContent.split(' ')[1]) > 60",
                           timeout=20000)
    _take(page, "trainer-swarm-L4.png", artifacts)
