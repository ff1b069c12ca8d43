"""Interactive HTML replays (beyond_grid_apps.replay, dsl.branches): the trace
says which branch acted and what the policy read, tracing changes no score,
the page is one self-contained file, `render -o x.html` and `--from` work,
and, in a real browser (Debian's chromium driven by Playwright), the page
plays, draws and highlights the branch of the current frame."""
import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from beyond_grid.engine import Game
from beyond_grid.registry import load_game_spec
from beyond_grid_apps.replay import (
    ReplayError,
    capture,
    pack,
    page_data,
    program_markup,
    render_page,
    runs,
    search_result,
    unpack,
    write_replay,
)
from dsl import parse, pretty, to_text
from dsl.branches import Probe, if_paths, layout

CLI = [sys.executable, "-m", "beyond_grid_cli"]
CHROMIUM = "/usr/bin/chromium"

# MouseCats' reference policy switches between its branches every few frames
SWITCHING = ("(if (< constant (rundist (dir self) Cat)) (go (- (left (maxDirection (rundist #0 Cat))) "
             "(maxDirection (raydist (left (- (dir cat) #0)))))) (if (< (raydist (dir self)) "
             "(x2 (raydist (to cat)))) (if (< constant (rundist (to cat) Cat)) (goto cat) "
             "(go (maxDirection (rundist #0 Cat)))) (go (dir self))))")


def _game(name):
    return Game(load_game_spec(name))


def _sub(node, path):
    for k in path:
        node = node.args[k]
    return node


# --- the program's layout and the probe --------------------------------------------------------------

@pytest.mark.parametrize("width", [20, 40, 72, 1 << 30])
def test_layout_is_pretty_with_the_place_of_every_node(width):
    node = parse(SWITCHING)
    text, spans = layout(node, width)
    assert text == (pretty(node, width) if width < 1 << 30 else to_text(node))
    assert len(spans) == sum(1 for _ in node.walk())
    for path, (s, e) in spans.items():
        # a node's span, with its line breaks and indentation closed up, is its canonical text
        assert re.sub(r"\s+", " ", text[s:e]).replace("( ", "(") == to_text(_sub(node, path))


def test_probe_names_each_if_by_its_offset_in_the_canonical_text():
    g = _game("mousecats")
    env = g.spec.player_template.env(effects=False)
    node = parse(SWITCHING)
    p = Probe(node, env)
    canon = to_text(node)
    assert p.text == canon and len(p.offsets) == 3
    assert all(canon.startswith("(if ", k) for k in p.offsets)
    assert p.offsets == sorted(p.offsets) and p.offsets[0] == 0


def test_the_trace_carries_branches_and_sensors_read():
    g = _game("mousecats")
    canon = to_text(parse(SWITCHING))
    frames = []
    g.episode(3, g.compile(SWITCHING), trace=frames.append, frames=300).run()
    acts = [ob["action"] for f in frames for ob in f["objects"] if ob["template"] == "Mouse" and "action" in ob]
    assert len(acts) == 300
    seen = set()
    for a in acts:
        assert a["branches"] and a["branches"][0][0] == 0          # the root if always runs first
        for off, took in a["branches"]:
            assert canon.startswith("(if ", off) and isinstance(took, bool)
        seen.add(tuple(tuple(b) for b in a["branches"]))
        assert set(a["sensors"]) <= {"cat"}
        # each if here tests (< a b): its two sides come with it, and decide it
        assert [c[0] for c in a["compared"]] == [off for off, _ in a["branches"]]
        assert all((c[1] < c[2]) == took for c, (_, took) in zip(a["compared"], a["branches"]))
        assert all(isinstance(v, int) for v in a["sensors"].values())
    assert len(seen) >= 2, "the policy should switch branches within 300 frames"
    assert all(a["sensors"].get("cat", -1) >= 0 for a in acts)      # every branch reads the cat
    json.dumps(frames, allow_nan=False)                             # a JSONL line each


def test_a_probe_evaluates_else_and_missing_else_branches():
    g = _game("chase")
    env = g.spec.player_template.env(effects=False)
    p = Probe(parse("(if (< 100 (distance self goal)) (goto goal))"), env)
    ep = g.episode(3, p, frames=5)
    st = ep.state
    robot = next(o for o in st.objects() if st.tpl[o] == g.player_index)
    assert p(ep.sim, robot) == (0, False, 0.0, 0.0)                 # no else: PASS
    # before any sensing goal is none, whose distance is W + H: the sides of the < come with the record
    assert p.record() == {"branches": [[0, False]], "sensors": {"goal": -1}, "compared": [[0, 100.0, 18.0]]}
    ep.step()
    p(ep.sim, robot)
    goal = p.record()["sensors"]["goal"]
    assert goal >= 0 and st.tpl[goal] == g.spec.template_names.index("Button")


def test_a_probe_computes_what_the_compiled_program_does_on_random_programs():
    import copy

    from dsl import compile_expr
    from tests.programs import program_env, random_program
    from tests.scenes import random_scene
    from tests.test_dsl_oracle import same
    env = program_env()
    ifs = 0
    for k in range(200):
        node = random_program(1000 + k, env=env, max_depth=5)
        fn = compile_expr(node, env)
        probe = Probe(node, env)
        rt, me = random_scene(k)
        rt2 = copy.deepcopy(rt)
        want, got = fn(rt, me), probe(rt2, me)
        assert same(got, want), to_text(node)
        assert rt.rng.random() == rt2.rng.random()          # the same draws, in order
        rec = probe.record()
        canon = to_text(node)
        assert all(canon.startswith("(if ", off) for off, _ in rec["branches"])
        assert {c[0] for c in rec["compared"]} <= {off for off, _ in rec["branches"]}
        assert set(rec["sensors"]) <= set(env.names)
        json.dumps(rec, allow_nan=False)
        ifs += len(rec["branches"])
    assert ifs > 50                                         # the programs did branch


@pytest.mark.parametrize("name", ["mousecats", "buttoncheese", "dodgeball", "lawnmower", "protectthechild"])
def test_tracing_does_not_change_the_score(name):
    g = _game(name)
    pol = g.compile(g.spec.policies["reference"])
    seed = g.spec.seeds[0]
    frames = 1200
    plain = g.episode(seed, pol, frames=frames)
    plain.run()
    traced_frames = []
    traced = g.episode(seed, pol, trace=traced_frames.append, frames=frames)
    traced.run()
    assert traced.score == plain.score and traced.frame == plain.frame
    assert traced.state.same_as(plain.state)
    assert any("branches" in ob.get("action", {}) for f in traced_frames for ob in f["objects"])


def test_the_replay_capture_keeps_the_score():
    g = _game("mousecats")
    pol = g.compile(SWITCHING)
    raw = capture(g, pol, 3)
    assert raw["score"] == g.play(pol, 3) and raw["frames"] == len(raw["rewards"])
    assert math.isclose(sum(raw["rewards"]), raw["score"])


# --- the page's data ---------------------------------------------------------------------------------

def test_pack_round_trips():
    vals = [0, 0, 0, 0, 0, 0, 3, 7, -30, 500, 500, 499, -10000, -10000, -9956, -10001] + [12] * 9
    assert unpack(pack(vals)) == vals
    assert pack([0] * 100) == "!z100!"
    assert "<" not in pack(range(-200, 200, 7)) and "\\" not in pack(range(-200, 200, 7))
    assert runs([1, 1, 2, 2, 2, None, 1], 1) == [[1, 1], [3, 2], [6, None], [7, 1]]


def test_program_markup_wraps_each_if_and_sensor():
    g = _game("mousecats")
    env = g.spec.player_template.env(effects=False)
    html, n = program_markup(parse(SWITCHING), env)
    assert n == 3 and html.count('class="if"') == 3 and html.count('class="kw"') == 3
    assert html.count('class="sensor" data-name="cat"') == sum(n.op == "cat" for n in parse(SWITCHING).walk()) == 4
    assert html.count('data-b="0"') == 3 and html.count('data-b="1"') == 3
    plain = re.sub(r"<[^>]+>", "", html).replace("&gt;", ">").replace("&lt;", "<")
    assert plain == pretty(parse(SWITCHING), 72)
    assert html.count("<span") == html.count("</span>")


def test_the_page_is_one_self_contained_file(tmp_path):
    g = _game("mousecats")
    out = tmp_path / "r.html"
    info = write_replay(g, g.compile(SWITCHING), [3, 4], out)
    text = out.read_text()
    assert info["bytes"] == len(text.encode()) < 700_000 and info["every"] == 1
    assert info["scores"] == [g.play(g.compile(SWITCHING), s) for s in (3, 4)]
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert "<link" not in text and "<script src" not in text and "import(" not in text
    m = re.search(r'<script id="data" type="application/json">(.*?)</script>', text, re.S)
    data = json.loads(m.group(1))
    assert [e["seed"] for e in data["episodes"]] == [3, 4] and data["ifs"] == 3
    ep = data["episodes"][0]
    mouse = next(t for t in ep["tracks"] if data["templates"][t["t"]]["name"] == "Mouse")
    xs = unpack(mouse["x"])
    assert len(xs) == mouse["f1"] - mouse["f0"] + 1
    st = g.initial_state(3)
    assert xs[0] == round(float(st.x[mouse["id"]]) * 100)
    assert len(ep["agents"]) == 1 and len({c for _f, c in ep["agents"][0]["path"]}) >= 2


def test_a_page_over_budget_keeps_every_kth_frame_and_says_so(tmp_path):
    g = _game("mousecats")
    info = write_replay(g, g.compile(SWITCHING), [3], tmp_path / "r.html", budget=40_000)
    assert info["every"] > 1
    text = (tmp_path / "r.html").read_text()
    assert f"every {info['every']}th frame" in text


def test_a_replay_needs_a_program():
    g = _game("chase")
    with pytest.raises(ReplayError):
        write_replay(g, g.compile(lambda rt, me, b=(): (0, False, 0.0, 0.0)), [3], "/tmp/never.html")
    pol = g.compile("(goto goal)")
    page = render_page(page_data(g, pol, [capture(g, pol, 3)]))
    assert page.count('<span class="if"') == 0 and "goal" in page


# --- a search's output folder ------------------------------------------------------------------------

def _search_folder(tmp_path, program, scores, game="MouseCats"):
    from synth.search import Best, SearchResult
    best = Best(program, min(v for v in scores.values() if v is not None), 10, 3, {str(k): v for k, v in
                                                                                  scores.items()})
    res = SearchResult(game, best, "time", 1.0, 10, {"tested": 4, "rollouts": 9},
                       eval={"seeds": list(scores), "scores": list(scores.values())})
    d = tmp_path / "search"
    d.mkdir()
    (d / "summary.json").write_text(json.dumps(res.to_json()))
    (d / "best.dsl").write_text(program + "\n")
    return d


def test_search_result_picks_the_worst_seed(tmp_path):
    d = _search_folder(tmp_path, SWITCHING, {3: 900.0, 4: 120.0, 5: 120.0, 6: 3000.0})
    got = search_result(d)
    assert got["seed"] == 4 and got["program"] == SWITCHING and got["game"] == "MouseCats"
    (d / "summary.json").write_text("{not json")
    with pytest.raises(ReplayError, match="summary.json"):
        search_result(d)
    with pytest.raises(ReplayError, match="no such directory"):
        search_result(tmp_path / "nothing")


def test_render_from_a_search_folder_replays_its_worst_seed(tmp_path):
    d = _search_folder(tmp_path, SWITCHING, {3: 900.0, 4: 120.0, 5: 800.0})
    out = tmp_path / "worst.html"
    r = subprocess.run(CLI + ["render", "--from", str(d), "-o", str(out)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "seed 4" in r.stdout and "worst seed is 4" in r.stderr
    m = re.search(r'<script id="data" type="application/json">(.*?)</script>', out.read_text(), re.S)
    assert [e["seed"] for e in json.loads(m.group(1))["episodes"]] == [4]


@pytest.mark.parametrize("args, message", [
    (["render", "--from", "DIR", "--policy", "(goto cat)", "-o", "OUT.html"], "not both"),
    (["render", "chase", "--from", "DIR", "-o", "OUT.html"], "not Chase"),
    (["render", "mousecats", "-o", "OUT.html"], "--policy"),
    (["render", "mousecats", "--policy", "reference", "--seed-list", "3,4", "-o", "OUT.png"], ".html"),
    (["render", "mousecats", "--policy", "reference", "--frame", "9", "-o", "OUT.html"], "--frame"),
    (["render", "mousecats", "--policy", "reference", "-o", "OUT.txt"], "or .html (a replay)"),
    (["render", "--from", "NOWHERE", "-o", "OUT.html"], "no such directory"),
])
def test_render_html_bad_input_is_one_line_and_status_2(tmp_path, args, message):
    d = _search_folder(tmp_path, SWITCHING, {3: 900.0, 4: 120.0})
    args = [a.replace("DIR", str(d)).replace("OUT", str(tmp_path / "o")).replace("NOWHERE", str(tmp_path / "n"))
            for a in args]
    r = subprocess.run(CLI + args, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and message in r.stderr, r.stderr


# --- in a real browser -------------------------------------------------------------------------------

def _browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("the browser test needs the playwright package (pip install playwright)")
    exe = CHROMIUM if Path(CHROMIUM).exists() else shutil.which("chromium")
    if not exe:
        pytest.skip("no browser: the browser test needs Debian's chromium (apt-get install chromium)")
    return sync_playwright, exe


def test_the_page_plays_and_highlights_the_branch_in_a_browser(tmp_path):
    sync_playwright, exe = _browser()
    g = _game("mousecats")
    pol = g.compile(SWITCHING)
    out = tmp_path / "r.html"
    write_replay(g, pol, [3], out)
    # what the trace says the mouse did, frame by frame: the (if, branch) pairs it took
    node = parse(SWITCHING)
    probe = Probe(node, g.spec.player_template.env(effects=False))
    index = {off: k for k, off in enumerate(probe.offsets)}
    taken = {}

    def hook(rec):
        for ob in rec["objects"]:
            if "branches" in ob.get("action", {}):
                taken[rec["frame"]] = {(index[o], int(t)) for o, t in ob["action"]["branches"]}
    g.episode(3, pol, trace=hook).run()
    assert len(if_paths(node)) == 3
    f1 = 10
    f2 = next(f for f in range(f1 + 1, max(taken)) if taken[f] != taken[f1])

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            errors = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(out.as_uri())
            page.wait_for_function("window.replay !== undefined && document.body.dataset.frame === '0'")
            before = page.evaluate("document.getElementById('arena').toDataURL()")
            page.click("#play")
            page.wait_for_function("Number(document.body.dataset.frame) >= 20", timeout=10_000)
            page.click("#play")                                      # pause
            assert page.evaluate("document.body.dataset.playing") == "0"
            after = page.evaluate("document.getElementById('arena').toDataURL()")
            assert after != before, "the canvas did not change while playing"

            def highlighted(f):
                page.evaluate(f"window.replay.seek({f})")
                assert page.evaluate("window.replay.frame") == f
                return {(int(e["if"]), int(e["b"])) for e in page.eval_on_selector_all(
                    "#program .br.on", "els => els.map(e => ({if: e.dataset.if, b: e.dataset.b}))")}

            h1, h2 = highlighted(f1), highlighted(f2)
            # a branch is highlighted where the trace says it ran (an if with no else shows nothing)
            assert h1 == {(k, b) for k, b in taken[f1]} and h2 == {(k, b) for k, b in taken[f2]}
            assert h1 != h2
            page.keyboard.press("ArrowRight")
            assert page.evaluate("window.replay.frame") == f2 + 1
            page.hover("#program .sensor")
            assert "cat (object)" in page.inner_text("#tip")
            assert errors == [], errors
        finally:
            browser.close()


def test_the_page_script_is_valid_javascript():
    """The replay's script is a real .js file (package data): node parses it."""
    node = shutil.which("node")
    if node is None:
        pytest.skip("no node here to parse the script")
    script = Path(__file__).resolve().parents[1] / "beyond_grid_apps" / "replay" / "page.js"
    r = subprocess.run([node, "--check", str(script)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
