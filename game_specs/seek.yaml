name: Seek
summary: A robot searches an open maze for a wandering target it sees only in line of sight.
rules: |
  The level is an open maze: the walls of a 5 x 5 maze of 4.8 m cells, with
  many of them knocked out, so long walls hide one part of the floor from
  another. The target (orange) wanders slowly (1 m/s), holding a heading for
  one to three seconds and turning away from walls. The robot does not know
  where the target is: its sensor `target` names the target only while a ray
  from the robot reaches it (nothing in between), and is none otherwise; its
  sense of the walls is its rays. Touching the target finds it: 1 point, and
  the target moves at once to a new place at least 10 m away. One minute, so
  a good policy sweeps the maze without getting stuck in a corner or a loop,
  and chains several finds. Waiting for the target to come into view finds
  almost nothing. `use` does nothing.
frames: 3600
seeds: 5
arena: {size: [24, 24]}
level:
  - maze: {cells: [5, 5], wall: 0.3, loops: 0.4}
objects:
  - name: robot
    shape: cylinder
    radius: 0.4
    height: 0.8
    colour: "#3b6fd4"
    character:
      speed: 3.0
      turn_rate: 270
      controller: policy
      sensors:
        target: {nearest: target, visible: true}
  - name: target
    shape: sphere
    radius: 0.45
    colour: "#f09a1a"
    spawn: {away_from: {object: robot, distance: 10}}
    character:
      speed: 1.0
      turn_rate: 180
      controller: {builtin: wander, turn_every: [60, 180], avoid: 1.5}
events:
  - on: contact
    between: [robot, target]
    do:
      - reward: 1
      - respawn: b
reward_per_frame: 1
reference: >-
  (if (== target none)
      (if (< (gap (dir self)) 2.5)
          (go (right (dir self)))
          (go (dir self)))
      (go (to target)))
trivial: "(goto target)"
