name: Vacuum
summary: A robot vacuum cleans as much floor as it can in a furnished flat with cul-de-sacs.
rules: |
  The flat is four rooms joined by doors, each with a few pieces of
  furniture that leave narrow corners and dead ends. Every floor tile
  (1 m) starts dirty; when the vacuum's centre passes over a dirty tile it
  is cleaned: 1 point each. The vacuum is slow and turns slowly, so time
  lost pushing into furniture, or circling in a room already clean, costs
  points; a good policy leaves a room through its door and covers the
  next. `(tile v)` tells whether the floor under self + v is still dirty.
  One minute.
frames: 3600
seeds: 50
arena: {size: [16, 12]}
level:
  - rooms: {rooms: [2, 2], door: 1.8, wall: 0.25, furniture: [1, 3], furniture_size: [[0.8, 2.4], [0.6, 1.6]]}
tiles: {cell: 1.0, cleared_by: vacuum, reward: 1}
objects:
  - name: vacuum
    shape: cylinder
    radius: 0.35
    height: 0.3
    colour: "#2e86c1"
    character:
      speed: 2.0
      turn_rate: 150
      controller: policy
reward_per_frame: 1
reference: >-
  (if (< (gap (dir self)) 2.5)
      (go (left (dir self)))
      (if (tile (dir self))
          (go (dir self))
          (if (tile (left (dir self))) (go (left (dir self))) (go (right (dir self))))))
trivial: "(go (dir self))"
