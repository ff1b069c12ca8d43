name: Chase
summary: A slow robot bumps into a fast, randomly wandering target as often as it can.
rules: |
  The robot (blue) is slower than the target (orange) and turns more slowly.
  The target wanders at random, holding a heading for half a second to two
  seconds and turning away from walls. Every time the robot starts touching
  the target it scores 1; a second point needs the two to part first, and at
  least half a second (30 frames) to pass. Boxes are scattered over the floor.
frames: 3600
seeds: 50
arena: {size: [24, 24]}
level:
  - boxes: {count: [3, 6], size: [[1, 3], [1, 3]], margin: 1.5}
objects:
  - name: robot
    shape: cylinder
    radius: 0.5
    height: 1.0
    colour: "#3b6fd4"
    character:
      speed: 3.0
      turn_rate: 180
      controller: policy
      sensors:
        target: {nearest: target}
  - name: target
    shape: sphere
    radius: 0.45
    colour: "#f09a1a"
    spawn: {away_from: {object: robot, distance: 8}}
    character:
      speed: 4.5
      turn_rate: 360
      controller: {builtin: wander, turn_every: [30, 120], avoid: 2.0}
events:
  - on: contact
    between: [robot, target]
    cooldown: 30
    do:
      - reward: 1
reward_bound: {amount: 1, frames: 30}   # the contact cooldown
reference: "(goto target)"
trivial: "(go (dir self))"
