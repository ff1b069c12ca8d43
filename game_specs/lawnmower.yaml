name: Lawnmower
summary: A mower cuts as much of a square lawn as it can in a minute (Koza's lawnmower, continuous).
rules: |
  The lawn is a grid of 1 m tiles over the whole 12 x 12 m garden, with a
  few round stones on it. Wherever the mower's centre passes over uncut
  grass, that tile is cut: 1 point each. The mower turns no tighter than
  about a metre's radius, so neat back-and-forth rows one tile apart are
  impossible; spirals, wide zig-zags and wall-following all cover the lawn
  at different speeds. `(tile v)` tells whether the grass under the point
  self + v is still uncut. The episode lasts one minute.
frames: 3600
seeds: 50
arena: {size: [12, 12]}
level:
  - pillars: {count: [1, 3], radius: [0.3, 0.6], margin: 1.5}
tiles: {cell: 1.0, cleared_by: mower, reward: 1}
objects:
  - name: mower
    shape: cylinder
    radius: 0.45
    height: 0.5
    colour: "#c0392b"
    character:
      speed: 2.5
      turn_rate: 150
      controller: policy
reward_per_frame: 1
reference: >-
  (if (tile (dir self))
      (go (dir self))
      (if (tile (left (dir self))) (go (left (dir self))) (go (right (dir self)))))
trivial: "(go (dir self))"
