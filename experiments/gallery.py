"""The benchmark's screenshots figure: every game's reference policy, side by
side with its name (docs/images/gallery.png), like the paper's figure of all
14 games. Each tile is a top-down frame of the first evaluation seed, `--frame` frames in.

    python experiments/gallery.py [--frame 900] [--columns 4] [--out docs/images/gallery.png]
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from PIL import Image, ImageDraw, ImageFont  # noqa: E402

from beyond_grid.registry import game_names  # noqa: E402
from beyond_grid.render import format_score  # noqa: E402
from experiments.game_docs import recorded_scores  # noqa: E402

TILE = 300


def shot(args):
    name, frame = args
    from beyond_grid.engines import load_game
    from beyond_grid.render import Painter
    game = load_game(name)
    ep = game.episode(game.spec.seeds[0], game.spec.policies["reference"])
    while not ep.done and ep.frame < frame:
        ep.step()
    img = Painter(game.spec, ep.state.level, max_side=TILE).draw(ep.state)
    return name, img


def score_line(name: str) -> str:
    """'reference min / mean  trivial min / mean' from the game's rules page."""
    try:
        rec = recorded_scores(name)
    except OSError:
        return ""
    parts = []
    for k in ("reference", "trivial"):
        v = rec.get(k)
        if v:
            parts.append(f"{'ref' if k == 'reference' else k} {format_score(min(v))} / {sum(v) / len(v):.1f}")
    return "  ".join(parts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frame", type=int, default=900, help="how far into the rollout each shot is")
    ap.add_argument("--columns", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "docs" / "images" / "gallery.png"))
    args = ap.parse_args(argv)
    names = game_names()
    with ProcessPoolExecutor(args.workers) as pool:
        shots = dict(pool.map(shot, [(n, args.frame) for n in names]))
    cols = args.columns
    rows = (len(names) + cols - 1) // cols
    label = 36
    sheet = Image.new("RGB", (cols * (TILE + 10) + 10, rows * (TILE + label + 10) + 10), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    for k, name in enumerate(names):
        img = shots[name]
        img.thumbnail((TILE, TILE))
        x = 10 + (k % cols) * (TILE + 10)
        y = 10 + (k // cols) * (TILE + label + 10)
        sheet.paste(img, (x + (TILE - img.width) // 2, y + (TILE - img.height) // 2))
        draw.text((x + TILE // 2 - 4 * len(name), y + TILE + 4), name, fill=(0, 0, 0), font=font)
        scores = score_line(name)
        if scores:
            w = draw.textlength(scores, font=font)
            draw.text((x + (TILE - w) // 2, y + TILE + 18), scores, fill=(90, 90, 90), font=font)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    sheet.save(args.out)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
