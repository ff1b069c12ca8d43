"""The benchmark's games, one YAML file each (docs/games.md)."""
