"""Regenerate every generated document, and record what each was made from.

    python -m experiments.docs [GAME ...] [--workers 2] [--keep-scores]
    python -m experiments.docs --check      # list the stale ones (exit 1 if any)

In order: each game's recorded scores (tests/data/scores/<game>.json), rules
page (docs/games/<game>.md) and picture (docs/images/<game>.png), by
experiments/game_docs.py; the replays (docs/replays/<game>.html), by
experiments/replays.py; the gallery (docs/images/gallery.png), by
experiments/gallery.py. Then docs/generated.json: for every generated file,
a hash of the files it is made from. tests/test_docs_fresh.py recomputes the
hashes, so a page whose spec, scores or generator changed since it was made
fails the suite; tests/test_games.py replays a sample of the recorded
scores, so an engine that scores differently fails it too. Scoring every
game on every seed takes a while (Hide, Seek, Vacuum and Lawnmower most);
`--keep-scores` makes everything else again from the recorded scores (the
pages, pictures, replays and gallery: one episode a game), for a change of
a generator or of the prose.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from beyond_grid.registry import find_spec, game_names, load_game_spec  # noqa: E402
from experiments import gallery, game_docs, replays  # noqa: E402

GENERATED = ROOT / "docs" / "generated.json"


def _rel(path: Path) -> str:
    return path.resolve().relative_to(ROOT).as_posix()


def inputs() -> dict[str, list[Path]]:
    """Each generated file (relative to the repository) -> the files it is made from."""
    exp = ROOT / "experiments"
    page_code = [exp / "game_docs.py", ROOT / "beyond_grid" / "describe.py"]
    picture_code = [exp / "game_docs.py", ROOT / "beyond_grid" / "render.py"]
    replay_code = [exp / "replays.py", *sorted((ROOT / "beyond_grid_apps" / "replay").glob("*.*"))]
    out: dict[str, list[Path]] = {}
    every = []
    for name in game_names():
        slug = game_docs.slug(name)
        made_from = [find_spec(name), game_docs.scores_file(name)]
        every += made_from
        out[f"docs/games/{slug}.md"] = made_from + page_code
        out[f"docs/images/{slug}.png"] = made_from + picture_code
        out[f"docs/replays/{slug}.html"] = made_from + replay_code
    out["docs/images/gallery.png"] = every + [exp / "gallery.py", ROOT / "beyond_grid" / "render.py"]
    return out


def digest(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(_rel(p).encode() + b"\0")
        h.update(p.read_bytes() if p.exists() else b"(missing)")
        h.update(b"\0")
    return h.hexdigest()[:16]


def recorded() -> dict[str, str]:
    return json.loads(GENERATED.read_text(encoding="utf-8")) if GENERATED.exists() else {}


def stale() -> list[str]:
    """The generated files that are missing, unrecorded, or whose inputs
    changed since they were made."""
    have = recorded()
    out = []
    for gen, made_from in inputs().items():
        if not (ROOT / gen).exists() or have.get(gen) != digest(made_from):
            out.append(gen)
    return out


def record(generated: list[str]) -> None:
    """Write the input hashes of `generated` into docs/generated.json."""
    table = inputs()
    have = recorded()
    have.update({gen: digest(table[gen]) for gen in generated})
    have = {gen: have[gen] for gen in sorted(have) if gen in table}
    GENERATED.write_text(json.dumps(have, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games to redo (default: all)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--keep-scores", action="store_true",
                    help="everything but the scores: the pages from the recorded scores, the pictures, "
                         "replays and gallery made again (a few minutes, where scoring takes a quarter hour)")
    ap.add_argument("--check", action="store_true", help="only list the stale files (exit 1 if any)")
    args = ap.parse_args(argv)
    if args.check:
        old = stale()
        print("\n".join(old) if old else "every generated file is fresh")
        return 1 if old else 0
    names = [load_game_spec(g).name for g in args.games] or game_names()
    workers = ["--workers", str(args.workers)]
    game_docs.main(names + workers + (["--keep-scores"] if args.keep_scores else []))
    replays.main(names + workers)
    gallery.main(workers)
    made = [f"docs/{kind}/{game_docs.slug(n)}.{ext}" for n in names
            for kind, ext in (("games", "md"), ("images", "png"), ("replays", "html"))] + ["docs/images/gallery.png"]
    record(made)
    left = stale()
    print(f"wrote {GENERATED.relative_to(ROOT)}; " + (f"still stale: {', '.join(left)}" if left else "all fresh"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
