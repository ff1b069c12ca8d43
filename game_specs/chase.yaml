# Ported from the original's games/Chase.lisp (mxgmn/BeyondTheGrid) and its games.lisp
# entry: (real "Chase" (numSeeds 50) (length 15) (minLength 21) (maxLength 21)).
name: Chase
summary: A robot tags a faster target that wanders at random, as often as it can.
rules: |
  A 9x9 open arena holding the robot (the player) and the target (a template
  named Button), both on random tiles. The target is faster (speed 1.5, so 3.6
  tiles a second and a sharper turn than the robot's 2.4): it flips a coin at
  birth; when a wall is less than 1 tile ahead it veers left (heads) or right
  (tails), otherwise it steers toward a fresh random direction every frame,
  so its heading does a random walk. Every time the target starts touching
  the robot the score goes up by 1; the two must separate before the next
  touch counts. The episode always runs 3600 frames. The robot senses the
  target (`goal`); its search adds raydist.
arena: [9, 9]
frames: 3600
seeds: 50
search: {length: 15, min_length: 21, max_length: 21}
player: Robot
templates:
  Button:
    shape: [cylinder, 0.4, 0.25]
    color: "ff004d"
    on_collision: "(if (Robot #0) (reward 1.0))"
    speed: 1.5
    let:
      r: "coin"
    policy: "(if (< (raydist dir) 1.0) (if r (go (left dir)) (go (right dir))) (go randomDirection))"
  Robot:
    shape: [cylinder, 0.4, 0.25]
    color: "442434"
    sensors:
      goal: "(closest self Button all)"
    functions: [raydist]
    patterns:
      - "(== none goal)"
    policy: "(if (< (raydist (to goal)) (x2 (raydist (dir self)))) (go (- (dir goal) (to goal))) (if (< constant (raydist (dir self))) (go (- (dir goal) (dir self))) (goto goal)))"
setup:
  - "(create Button)"
  - "(create Robot)"
policies:
  # with more than 2.5 of room ahead, run along the target's heading so it bumps into the robot; nearer a wall, cut toward it, leaning along its heading
  reference: "(if (< constant (raydist (dir self))) (go (dir goal)) (go (+ (dir goal) (to goal))))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
    - "(go (maxDirection (* (raydist #0) (* (square (alignment #0 (to goal))) (alignment #0 (- (dir goal) (to goal)))))))"
    - "(go (maxDirection (* (raydist #0) (* (alignment #0 (from goal)) (square (alignment #0 (- (dir goal) (from goal))))))))"
