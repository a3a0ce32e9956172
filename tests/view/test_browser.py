"""The page in a real browser: each view, a parameter reaching its node, the trace stepper
ending on the dead marking of figure 3.17, and bad input shown in the page."""

from __future__ import annotations

import contextlib
import io
import re
import time

from petriflow.cli import main
from tests.view.conftest import HERE, ROOT, require_view

require_view()

FIGURE = str(ROOT / "examples" / "figure_3_17.py")
GAINS = str(HERE / "param_graph.py")

#: What ``petriflow check examples/figure_3_17.py --prune relay`` says of the dead marking.
DEAD_JOIN = "node join holds its lock and waits for input on relay.out->join.x"


def _until(predicate, what, seconds=10.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_graph_view_shows_nodes_legend_ports_and_a_nodes_net(serve, page):
    server = serve(FIGURE)
    page.goto(server.url)
    page.wait_for_selector("#graph-svg g.node")
    titles = page.locator("#graph-svg g.node title").all_text_contents()
    assert {"camera", "split", "relay", "join"} <= set(titles)
    assert "event → slot" in page.inner_text("#legend")
    page.click("#graph-svg g.node[data-node=split]")
    details = page.inner_text("#details")
    assert "split: Split" in details
    assert re.search(r"output\s+a\s+int\s+emits=maybe", details)
    page.click("#show-net")
    page.wait_for_selector("#net-svg svg")
    # the net's transitions carry their names as tooltips
    assert 'title="split/ti' in page.inner_html("#net-svg")
    assert "compiled net of split" in page.inner_text("#net-title")
    # an arc names the ports of the connections it draws
    assert "split.a → relay.x" in page.locator(
        "#graph-svg g.edge[data-edge='split->relay'] title").text_content()
    # an arc is a thin curve: its box's centre may lie off the line, so the click is sent to it
    page.locator("#graph-svg g.edge[data-edge='split->relay']").dispatch_event("click")
    page.click(".show-conn-net")
    page.wait_for_function("document.querySelector('#net-title').textContent"
                           ".includes('split.a->relay.x')")
    page.click("#net-hide")
    assert page.locator("#net-box").is_hidden()


def test_proof_stepper_ends_on_the_dead_marking_of_figure_3_17(serve, page):
    server = serve(FIGURE, prune=("relay",))
    page.goto(server.url)
    page.wait_for_selector("#graph-svg g.node")
    page.click("button[data-tab=proof]")
    assert page.input_value("#check-prune") == "relay"
    page.click("#check-run")
    page.wait_for_selector("#stepper:not([hidden])")
    assert "deadlock: violated" in page.inner_text("#verdict")
    # the check answers on the dead marking: 16 firings, as petriflow check reports
    assert page.inner_text("#s-pos") == "step 16 / 16"
    final = page.inner_text("#s-final")
    assert "dead marking" in final and DEAD_JOIN in final
    join = page.locator("#graph-svg g.node[data-node=join]")
    assert "dead" in join.get_attribute("class")
    # join waits forever for relay's message, and relay for split's (it dropped the ⊥)
    for edge in ("relay->join", "split->relay"):
        arc = page.locator(f"#graph-svg g.edge[data-edge='{edge}']")
        assert "missing" in arc.get_attribute("class")
    assert "missing" not in page.locator(
        "#graph-svg g.edge[data-edge='split->join']").get_attribute("class")
    page.click("#s-first")
    page.wait_for_function("document.querySelector('#s-pos').textContent === 'step 0 / 16'")
    assert page.inner_text("#s-text") == "the initial marking"
    assert "dead" not in join.get_attribute("class")
    assert "lock" in join.get_attribute("class")
    page.click("#s-fwd")
    assert "camera started processing" in page.inner_text("#s-text")
    assert "busy" in page.locator("#graph-svg g.node[data-node=camera]").get_attribute("class")
    page.click("#s-last")
    page.click("#s-back")
    assert page.inner_text("#s-pos") == "step 15 / 16"
    assert page.locator("#s-final").is_hidden()
    page.keyboard.press("ArrowRight")
    assert page.inner_text("#s-pos") == "step 16 / 16"
    page.wait_for_function("document.querySelector('#net-title').textContent"
                           ".includes('dead marking')")
    # the marked places of the dead marking are drawn thick on the net
    assert page.locator("#net-svg svg").count() == 1


def test_a_check_json_result_opens_in_the_stepper(serve, page, tmp_path):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["check", FIGURE, "--prune", "relay", "--property", "deadlock",
                     "--json"]) == 1
    result = tmp_path / "result.json"
    result.write_text(out.getvalue(), encoding="utf-8")
    server = serve(FIGURE)
    page.goto(server.url)
    page.wait_for_selector("#graph-svg g.node")
    page.click("button[data-tab=proof]")
    page.set_input_files("#result-file", str(result))
    page.wait_for_selector("#stepper:not([hidden])")
    assert page.inner_text("#s-pos") == "step 16 / 16"
    assert page.input_value("#check-prune") == "relay"
    assert DEAD_JOIN in page.inner_text("#s-final")


def test_live_run_taps_and_a_parameter_change_reaches_the_node(serve, page):
    server = serve(GAINS)
    page.goto(server.url)
    page.wait_for_selector("#graph-svg g.node")
    page.click("button[data-tab=run]")
    assert page.locator("#param-level-gain").get_attribute("type") == "number"
    page.click("#r-start")
    page.wait_for_function("document.querySelector('#r-status').textContent"
                           ".startsWith('running')")
    page.click("#r-conns tr[data-connection='level.out->show.x']")
    page.wait_for_selector("#tap-messages li")
    assert "0.5" in page.inner_text("#tap-messages")
    page.wait_for_function("[...document.querySelectorAll('#r-nodes td')]"
                           ".some(td => td.textContent === 'level')")
    page.fill("#param-level-gain", "2.5")
    page.dispatch_event("#param-level-gain", "change")
    page.wait_for_function("document.querySelector('.param .note').textContent"
                           " === 'set to 2.5'")
    runtime = server.session.live.runtime
    assert runtime is not None and runtime.node("level").params["gain"] == 2.5
    _until(lambda: "2.5" in page.inner_text("#tap-messages"), "the new gain on the tap")
    # a value of the wrong type is refused with the runtime's type error
    refused = page.evaluate("""async () => (await fetch('/api/param', {method: 'POST',
        headers: {'Content-Type': 'application/json'},
        body: JSON.stringify({node: 'level', name: 'gain', value: 'high'})})).json()""")
    assert "parameter 'gain' is declared float" in refused["error"]
    assert runtime.node("level").params["gain"] == 2.5
    page.click("#r-pause")
    page.wait_for_function("document.querySelector('#r-status').textContent"
                           ".startsWith('paused')")
    before = server.session.live.runtime.steps
    page.click("#r-step")
    _until(lambda: server.session.live.runtime.steps == before + 1, "one more firing")
    page.click("#r-stop")
    page.wait_for_function("document.querySelector('#r-status').textContent === 'idle'")
    assert server.session.live.runtime is None


def test_bad_input_shows_as_an_error_in_the_page(serve, page):
    server = serve(FIGURE)
    page.goto(server.url)
    page.wait_for_selector("#graph-svg g.node")
    page.fill("#open-path", str(ROOT / "README.md"))
    page.click("#open-form button")
    page.wait_for_selector("#error:not([hidden])")
    assert "is no graph file" in page.inner_text("#error")
    page.click("button[data-tab=run]")
    refused = page.evaluate("async () => (await fetch('/api/tap?connection=a->b')).json()")
    assert "has no connection 'a->b'" in refused["error"]


def test_world_view_draws_the_mission_robot_laser_and_trajectory(serve, page):
    server = serve(ROOT / "examples" / "patsy_mission.py")
    page.goto(server.url)
    page.wait_for_selector("#graph-svg g.node")
    assert page.locator("#world-tab").is_visible()
    page.click("#world-tab")
    page.evaluate("fetch('/api/run/start', {method: 'POST'})")
    page.wait_for_function("document.querySelector('#w-log').textContent.includes('AGV at')")
    _until(lambda: server.session.live.capture.data.get("world", {}).get("robots", [{}])[0]
           .get("laser"), "a laser scan")
    # the node holding the activity (the path follower to the pick-up) has its outline
    page.wait_for_selector("#graph-svg g.node.active[data-node=to_pickup]")
    # the robot is drawn in its colour (#c0392b) somewhere on the canvas
    red = page.evaluate("""() => {
        const c = document.querySelector('#world'), d = c.getContext('2d')
            .getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4)
            if (d[i] === 192 && d[i + 1] === 57 && d[i + 2] === 43) n++;
        return n; }""")
    assert red > 0
    page.evaluate("fetch('/api/run/stop', {method: 'POST'})")
