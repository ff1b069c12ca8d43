"""Generated documents are made again when what they are made from changes:
docs/generated.json records a hash of each one's inputs (its spec, its
recorded scores, its generator), and `python -m experiments.docs` rewrites
it with them."""
import json

from experiments import docs


def test_every_generated_document_is_fresh():
    old = docs.stale()
    assert not old, ("made from files that changed since (or never recorded): " + ", ".join(old) +
                     "; run python -m experiments.docs (or name the games)")


def test_a_changed_input_makes_its_documents_stale(tmp_path, monkeypatch):
    table = docs.inputs()
    spec = table["docs/games/chase.md"][0]
    copy = tmp_path / spec.name
    copy.write_bytes(spec.read_bytes() + b"\n# an edit\n")
    moved = {gen: [copy if p == spec else p for p in made] for gen, made in table.items()}
    monkeypatch.setattr(docs, "inputs", lambda: moved)
    monkeypatch.setattr(docs, "_rel", lambda p: p.name)   # the copy lies outside the repository
    fresh = {gen: docs.digest(made) for gen, made in table.items()}
    monkeypatch.setattr(docs, "recorded", lambda: fresh)
    assert set(docs.stale()) >= {"docs/games/chase.md", "docs/images/chase.png", "docs/replays/chase.html",
                                 "docs/images/gallery.png"}
    assert "docs/games/vacuum.md" not in docs.stale()


def test_the_recorded_scores_cover_every_seed():
    from beyond_grid.registry import game_names, load_game_spec
    from experiments.game_docs import KINDS, scores_file
    for name in game_names():
        data = json.loads(scores_file(name).read_text())
        spec = load_game_spec(name)
        assert data["seeds"] == list(spec.seeds), name
        assert all(len(data[k]) == len(spec.seeds) for k in KINDS), name


def test_the_file_policies_table_is_its_data():
    """docs/fidelity.md's file-policies table is the one tests/data/file_policies.json makes
    (python -m experiments.file_policies writes both), and it names every file policy."""
    from beyond_grid.registry import game_names, load_game_spec
    from experiments import file_policies as fp
    data = json.loads(fp.DATA.read_text(encoding="utf-8"))
    text = fp.FIDELITY.read_text(encoding="utf-8")
    shown = text.split(fp.START, 1)[1].split(fp.END, 1)[0].strip()
    assert shown == fp.table(data)
    for name in game_names():
        names = [w for w in load_game_spec(name).policy_names() if w.startswith("original")]
        assert sorted(data[name]) == sorted(names), name
