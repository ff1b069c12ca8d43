"""Interactive replays of every game's reference policy on its first
evaluation seed, for the rules pages: docs/replays/<lowercase name>.html
(beyond_grid_apps.replay; each page self-contained, under ~700 KB), and with
--screenshot a picture of one of them in a real browser
(docs/images/replay.png; needs the playwright package and Debian's
chromium, no browser download).

    python experiments/replays.py [GAME ...] [--out docs/replays] [--workers 2]
    python experiments/replays.py --screenshot [--shot-game MouseCats --shot-frame 420]
"""
from __future__ import annotations

import argparse
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from beyond_grid.registry import game_names  # noqa: E402

CHROMIUM = "/usr/bin/chromium"


def one(args) -> dict:
    name, out_dir = args
    from beyond_grid.engines import load_game
    from beyond_grid_apps.replay import write_replay
    game = load_game(name)
    policy = game.compile(game.spec.policies["reference"], origin=f"{game.spec.file}: reference")
    seed = game.spec.seeds[0]
    t = time.perf_counter()
    note = (f"The reference policy of {game.spec.name} (policies.reference in its spec) on seed {seed}, the first "
            "evaluation seed; written by experiments/replays.py.")
    info = write_replay(game, policy, [seed], Path(out_dir) / f"{game.spec.name.lower()}.html", note=note)
    info["seconds"] = time.perf_counter() - t
    info["game"] = game.spec.name
    return info


def screenshot(page: Path, out: Path, frame: int) -> None:
    """A picture of the replay at `frame`, the cursor on the program's first
    sensor name (its value shown), as a reader sees it."""
    from playwright.sync_api import sync_playwright
    exe = CHROMIUM if Path(CHROMIUM).exists() else shutil.which("chromium")
    if not exe:
        raise SystemExit("--screenshot needs Debian's chromium (apt-get install chromium)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        try:
            pg = browser.new_page(viewport={"width": 1240, "height": 800})
            errors: list[str] = []
            pg.on("pageerror", lambda e: errors.append(str(e)))
            pg.goto(page.resolve().as_uri())
            pg.wait_for_function("window.replay !== undefined")
            pg.evaluate(f"window.replay.seek({frame})")
            if pg.query_selector("#program .sensor"):
                pg.hover("#program .sensor")
            pg.screenshot(path=str(out), clip={"x": 0, "y": 0, "width": 1240, "height": 760})
            if errors:
                raise SystemExit(f"{page}: the page reported errors: {errors}")
        finally:
            browser.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="game names (default: all 14)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "replays"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--screenshot", action="store_true", help="only take docs/images/replay.png")
    ap.add_argument("--shot-game", default="MouseCats")
    ap.add_argument("--shot-frame", type=int, default=420)
    ap.add_argument("--shot-out", default=str(ROOT / "docs" / "images" / "replay.png"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.screenshot:
        page = out / f"{args.shot_game.lower()}.html"
        if not page.exists():
            one((args.shot_game, str(out)))
        screenshot(page, Path(args.shot_out), args.shot_frame)
        print(f"wrote {args.shot_out}")
        return 0
    out.mkdir(parents=True, exist_ok=True)
    names = args.games or game_names()
    jobs = [(n, str(out)) for n in names]
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(one, jobs))
    else:
        results = [one(j) for j in jobs]
    for r in results:
        sub = "" if r["every"] == 1 else f", positions every {r['every']} frames"
        print(f"{r['game']:16s} {r['bytes'] / 1024:6.0f} KB{sub}  score {r['scores'][0]:g} in {r['frames'][0]} "
              f"frames  {r['seconds']:.1f}s  {r['file']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
