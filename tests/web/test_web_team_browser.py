"""A team in the trainer, in real Chromium: forage's two scouts and four pushers under their coordinators.

Every robot is drawn with its role and a link to its coordinator, and a card under the pointer says who it
is; every lesson card names the level it trains, and a lesson's own world is entered only when asked; the New HFA form offers, for each level, only what that
level can use (the robots' behaviours and sensors at level 0; at a level of coordinators, its children's
behaviours, its own team behaviours and its team features).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from hitab.web.server import Trainer

pytestmark = pytest.mark.browser


@pytest.fixture
def forage_page(serve: Callable[..., tuple[Trainer, str]], page: Any) -> Any:
    _, url = serve("forage", tps=10)
    page.goto(url)
    page.wait_for_selector("#drive-badge:text('driving')")
    page.wait_for_function("() => window.hitabPage.header && window.hitabPage.library")
    return page


def _hover_agent(page: Any, agent: int) -> str:
    """Move the pointer onto ``agent`` as the page draws it; the hover card's text."""
    x, y = page.evaluate("""a => {
        const app = window.hitabPage, v = app.view, R = app.robots, RS = R.length / app.header.n;
        const copy = app.scene.per_copy ? Math.floor(a / app.scene.per_copy) : 0;  // rooms side by side
        const ox = v.left + (copy % v.cols) * (v.W * v.scale + v.gap);
        const oy = v.pad + Math.floor(copy / v.cols) * (v.H * v.scale + v.gap);
        const rect = document.querySelector('#world').getBoundingClientRect();
        return [rect.left + ox + R[a * RS] * v.scale, rect.top + oy + (v.H - R[a * RS + 1]) * v.scale];
    }""", agent)
    page.mouse.move(x, y)
    page.wait_for_selector(f'#hover-card[data-agent="{agent}"]:not([hidden])')
    text: str = page.locator("#hover-card").inner_text()
    return text


def test_robots_show_their_role_and_coordinator(forage_page: Any) -> None:
    page = forage_page
    page.wait_for_function("() => window.hitabPage.team && window.hitabPage.team.n === 6")
    team = page.evaluate("() => window.hitabPage.team")
    assert team["roles"] == ["scout", "scout", "pusher", "pusher", "pusher", "pusher"]
    assert team["group_roles"] == ["pool", "box0", "box1"]
    card = _hover_agent(page, 2)
    assert "role pusher" in card and "coordinator 0 of level 1 (pool)" in card, card
    card = _hover_agent(page, 0)
    assert "role scout" in card, card
    # The links are drawn: the pool coordinator's diamond, in its colour, at its robots' centre.
    colour = page.evaluate("""() => {
        const app = window.hitabPage, v = app.view, R = app.robots, n = app.header.n, RS = R.length / n;
        const c = document.querySelector('#world'), g = c.getContext('2d');
        let x = 0, y = 0;
        for (let a = 0; a < n; a++) { x += v.left + R[a * RS] * v.scale; y += v.pad + (v.H - R[a * RS + 1]) * v.scale; }
        const px = g.getImageData(Math.round(x / n * v.dpr), Math.round(y / n * v.dpr), 1, 1).data;
        return [px[0], px[1], px[2]];
    }""")
    assert colour == [0x1C, 0x7E, 0xD6], f"no coordinator drawn at the pool's centre: {colour}"


def test_a_team_of_more_than_64_robots_shows_roles_and_coordinators(
    serve: Callable[..., tuple[Trainer, str]], page: Any,
) -> None:
    # Twelve rooms side by side: 72 robots under 36 coordinators of level 1 (a pool and two crews a room).
    _, url = serve("forage", tps=10, agents=12)
    page.goto(url)
    page.wait_for_selector("#drive-badge:text('driving')")
    page.wait_for_function("() => window.hitabPage.team && window.hitabPage.team.n === 72")
    page.evaluate("""() => {
        const g = document.querySelector('#world').getContext('2d'), f = g.fillText.bind(g);
        window.letters = [];
        g.fillText = (t, ...a) => { if (t.length === 1) window.letters.push(t); return f(t, ...a); };
    }""")
    page.wait_for_function("() => window.letters.length >= 72")
    letters = page.evaluate("() => window.letters.slice(0, 72)")
    assert letters == (["S", "S", "P", "P", "P", "P"] * 12), letters
    # The pointer over room 1's first pusher (agent 8): its card; its coordinator (3, room 1's pool) is drawn.
    card = _hover_agent(page, 8)
    assert "role pusher" in card and "coordinator 3 of level 1 (pool)" in card, card
    page.wait_for_timeout(300)
    colour = page.evaluate("""() => {
        const app = window.hitabPage, t = app.team, v = app.view;
        const px = document.querySelector('#world').getContext('2d')
            .getImageData(Math.round(t.sx[3] * v.dpr), Math.round(t.sy[3] * v.dpr), 1, 1).data;
        return [px[0], px[1], px[2]];
    }""")
    assert colour == [0x9C, 0x36, 0xB5], f"room 1's pool is not drawn at its robots' centre: {colour}"


def test_lesson_cards_name_their_level(forage_page: Any) -> None:
    page = forage_page
    page.click(".tab[data-tab=library]")
    level = {name: page.locator(f'.lib-item.lesson[data-name="{name}"] .level').inner_text()
             for name in ("search", "reach", "explore", "crew", "forage")}
    assert level == {"search": "trains the robots (level 0)", "reach": "trains the robots (level 0)",
                     "explore": "trains the coordinators of level 1", "crew": "trains the coordinators of level 1",
                     "forage": "trains the coordinators of level 2"}


def _where(page: Any, text: str) -> None:
    page.wait_for_function("t => document.querySelector('#world-where').textContent.startsWith(t)", arg=text)


def test_a_lesson_s_own_world_is_a_step_of_its_own(forage_page: Any) -> None:
    page = forage_page
    page.click(".tab[data-tab=library]")
    card = '.lib-item.lesson[data-name="search"]'
    assert page.locator('.lib-item.lesson[data-name="explore"] button.own-world').count() == 0  # none of its own
    page.click(f'{card} button:text("Start lesson")')
    page.wait_for_function("() => document.querySelector('#hfa-name').textContent === 'search'")
    # Started where the page is: the whole room, with the way into the lesson's own world offered.
    _where(page, "the whole field, 6 agents")
    assert page.locator("#world-switch").inner_text() == "Teach in search's own world"
    page.click("#world-switch")
    _where(page, "search's own world, 1 agent")
    page.wait_for_function("() => document.querySelector('#log').textContent.includes("
                           "'the world changed: 1 agent now, 6 before: search is taught in its own world')")
    page.click("#world-switch:text('Back to the whole field')")
    _where(page, "the whole field, 6 agents")
    # Once started, its card trains it again where it is, or in its own world.
    page.click(".tab[data-tab=library]")
    page.click(f'{card} button:text("Train again")')
    page.wait_for_function("() => document.querySelector('#status').textContent.includes('training search')")
    _where(page, "the whole field, 6 agents")
    page.click(".tab[data-tab=library]")
    page.click(f'{card} button:text("Train in its own world")')
    _where(page, "search's own world, 1 agent")
    assert page.locator("#hfa-name").inner_text() == "search"


def _options(page: Any, selector: str) -> list[str]:
    values: list[str] = page.locator(selector).first.evaluate("s => [...s.options].map(o => o.value)")
    return values


def test_the_new_hfa_form_offers_what_its_level_can_use(forage_page: Any) -> None:
    page = forage_page
    page.click(".tab[data-tab=new]")
    state, feature = "#new-states .state-row select", "#new-features .state-row select"
    assert page.locator("#new-level").input_value() == "0"
    robots = (_options(page, state), _options(page, feature))
    assert "goto" in robots[0] and "recruit" not in robots[0], robots[0]
    assert "visible" in robots[1] and "n_pushers" not in robots[1] and "box_known" not in robots[1], robots[1]
    page.locator("#new-level").select_option("1")
    page.click("#new-add-feature")
    crews = (_options(page, state), _options(page, feature))
    assert "goto" in crews[0] and "recruit" not in crews[0], crews[0]  # a crew commands its robots' behaviours
    assert "n_pushers" in crews[1] and "visible" not in crews[1] and "box_known" not in crews[1], crews[1]
    page.locator("#new-level").select_option("2")
    top = (_options(page, state), _options(page, feature))
    assert "recruit" in top[0] and "goto" not in top[0], top[0]  # its own team behaviour, not the robots'
    assert "box_known" in top[1] and "n_pushers" not in top[1] and "visible" not in top[1], top[1]
    assert {"done", "failed"} <= set(top[0])
    # The level the trainer trains changes: the form follows it.
    page.locator("#level-select").select_option("1")
    page.wait_for_function("() => document.querySelector('#new-level').value === '1'")
    assert "n_pushers" in _options(page, feature) and "box_known" not in _options(page, feature)


def test_the_form_knows_the_level_of_an_hfa_it_made_for_coordinators(forage_page: Any) -> None:
    # An HFA for the coordinators of level 1 whose one state is the robots' stop and that reads only done:
    # its definition alone would put it with the robots.
    page = forage_page
    page.click(".tab[data-tab=new]")
    page.locator("#new-level").select_option("1")
    page.fill("#new-name", "halt_all")
    page.locator("#new-states .state-row input.nm").fill("halt")
    page.locator("#new-states .state-row select").first.select_option("stop")
    page.click("#new-form button[type=submit]")
    page.wait_for_function("() => document.querySelector('#hfa-name').textContent === 'halt_all'")
    assert page.locator("#agent-line").inner_text() == "on coordinator 0 (level 1)"
    page.wait_for_function("() => (window.hitabPage.library.hfas.find(h => h.name === 'halt_all') || {}).level === 1")
    page.click(".tab[data-tab=new]")
    state = "#new-states .state-row select"
    page.locator("#new-level").select_option("2")
    assert "halt_all" in _options(page, state)  # a level-2 coordinator commands it
    page.locator("#new-level").select_option("1")
    assert "halt_all" not in _options(page, state)
    page.locator("#new-level").select_option("0")
    assert "halt_all" not in _options(page, state)
