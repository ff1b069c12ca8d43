name: Pathfinding
summary: A robot finds its way to goal after goal through a maze, seeing only by rays.
rules: |
  The level is a maze of corridors (3 m wide, some loops). The goal (a yellow
  marker that rays pass through: the robot knows where it is, not how to get
  there) scores 1 when the robot touches it, and moves at once to a new place
  at least 8 m away. The robot has no map: its only sense of the walls is its
  rays. One minute, so a good policy chains several goals.
frames: 3600
seeds: 5
arena: {size: [24, 24]}
level:
  - maze: {cells: [6, 6], wall: 0.3, loops: 0.4}
objects:
  - name: robot
    shape: cylinder
    radius: 0.5
    height: 1.0
    colour: "#3b6fd4"
    character:
      speed: 3.0
      turn_rate: 270
      controller: policy
      sensors:
        goal: {nearest: goal}
  - name: goal
    shape: cylinder
    radius: 0.5
    height: 0.2
    colour: "#e8c21a"
    body: ghost
    rays: false
    spawn: {away_from: {object: robot, distance: 6}}
events:
  - on: contact
    between: [robot, goal]
    do:
      - reward: 1
      - respawn: b
reward_bound: {amount: 1, frames: 99}   # a new goal is >= 6 m away: 4.95 m at 3 m/s
reference: >-
  (if (< (distance self goal) (raydist (to goal)))
      (goto goal)
      (if (< (gap (dir self)) 2.5)
          (go (right (dir self)))
          (if (< (x2 2.5) (gap (left (dir self))))
              (go (left (dir self)))
              (go (dir self)))))
trivial: "(goto goal)"
