"""``hitab serve --env gymnasium:BabyAI-PickupLoc-v0`` in a real browser: the grid drawn from the world's scene
with the mission above it, and ``goto`` taught by keys as BabyAI's bot would move, then tested."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hitab.adapters.babyai import BabyAIWorld
from hitab.web.server import Trainer


def _world(trainer: Trainer) -> BabyAIWorld:
    w = trainer.session.world
    assert isinstance(w, BabyAIWorld)
    return w


def _want(trainer: Trainer) -> str:
    """The key the bot's move asks for now: its action, or done once the target is in front."""
    w = _world(trainer)
    if w.compute("facing", np.array([0]), {"T": "mission(T)"})[0]:
        return "done"
    return w.bot_action(0)


def _step(page: Any, trainer: Trainer) -> None:
    tick = trainer.session.runtime.tick
    page.keyboard.press(".")
    deadline = time.monotonic() + 10
    while trainer.session.runtime.tick == tick and time.monotonic() < deadline:
        time.sleep(0.005)
    assert trainer.session.runtime.tick > tick, "a step did not advance the world"


def _new_episode(page: Any, trainer: Trainer) -> None:
    before = trainer.session.episode
    page.keyboard.press("r")
    page.wait_for_function("() => true")
    deadline = time.monotonic() + 10
    while trainer.session.episode == before and time.monotonic() < deadline:
        time.sleep(0.01)
    assert trainer.session.episode != before


@pytest.mark.browser
def test_goto_taught_by_keys_on_babyai(serve: Callable[..., tuple[Trainer, str]], page: Any, artifacts: Path) -> None:
    trainer, url = serve("gymnasium:BabyAI-PickupLoc-v0", tps=30)
    page.goto(url)
    page.wait_for_selector("#conn-text:text('connected')")
    # The grid is drawn by the page from the world's scene (not an env picture), the mission above it.
    assert page.locator("#world").is_visible() and page.locator("#env-frame").count() == 0
    page.wait_for_function("t => document.querySelector('#caption').textContent === t",
                           arg=_world(trainer).missions[0].text)
    assert page.locator("#caption").inner_text().startswith("pick up")

    page.keyboard.press(" ")  # pause: one tick at a time from here
    page.wait_for_selector("#pause-label:text('Run')")
    page.click(".tab[data-tab=library]")
    page.click('.lib-item.lesson[data-name="goto"] button:text("Start in its own world")')
    page.wait_for_selector('#state-buttons .state-btn[data-state="forward"]')
    keys = {s: page.locator(f'#state-buttons .state-btn[data-state="{s}"] kbd').inner_text()
            for s in ("left", "right", "forward", "toggle", "done")}
    # goto is taught in its own level, GoToObj: a new mission shows above the grid.
    page.wait_for_function("t => document.querySelector('#caption').textContent === t",
                           arg=_world(trainer).missions[0].text)
    assert page.locator("#caption").inner_text().startswith("go to")

    # Training: press what the bot would do whenever that changes, one tick at a time, for three episodes.
    reached = 0
    for episode in range(3):
        if episode:
            _new_episode(page, trainer)
        for _ in range(64):
            w = _world(trainer)
            if w.episode_over[0]:
                break
            want = _want(trainer)
            if want in keys and want != trainer.session.state():
                page.keyboard.press(keys[want])
                page.wait_for_function("s => document.querySelector('#state-buttons .state-btn.current')"
                                       "?.dataset.state === s", arg=want)
            _step(page, trainer)
        reached += bool(_world(trainer).succeeded[0])
    assert reached == 3, f"only {reached} of 3 demonstrated episodes reached the target"
    page.wait_for_function("() => Number(document.querySelector('.tab[data-tab=examples] .count').textContent) >= 3")
    page.screenshot(path=str(artifacts / "babyai-1-trained.png"))

    # Testing: learn, then let goto run new episodes on its own until one reaches its target.
    page.keyboard.press("t")
    page.wait_for_selector("#mode-testing.on")
    page.wait_for_function("() => document.querySelector('#log').textContent.includes('learned')")
    clean = 0
    for _ in range(4):
        _new_episode(page, trainer)
        for _ in range(64):
            if _world(trainer).episode_over[0]:
                break
            _step(page, trainer)
        clean += bool(_world(trainer).succeeded[0])
        if clean:
            break
    assert clean, f"the learned goto reached no target on its own: {trainer.session.describe('forward', 'goto')}"
    page.screenshot(path=str(artifacts / "babyai-2-tested.png"))
