# Ported from the original's games/Pathfinding.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (search "Pathfinding" (numSeeds 5) (maxLength 20)).
name: Pathfinding
summary: A robot reaches goal after goal among random walls.
rules: |
  A 16x16 arena with twelve random wall segments four tiles long (scattered
  walls, not a maze); every open region is joined to the others and the
  pockets that cannot be joined are filled in. A goal (a template named
  Cheese) and the robot (the player) start on random tiles. A robot touching
  the goal scores 1 and the goal is replaced by a new one on a random free
  tile, with no minimum distance. The episode always runs 3600 frames. The
  robot senses the goal (`goal`, known through walls) and whether it sees it
  (`s`); its search adds raydist and gap.
arena: [16, 16]
frames: 3600
seeds: 5
search: {max_length: 20}
player: Robot
level:
  - for: 12
    do: [{apply: [AAAA, WWWW]}]
  - markov: [[AW/WA, AA/WA]]
  - apply: [AA/AA, EE/EE]
  - markov: [[EA, EE], [EWA, EEE]]
  - par: [A, S]
  - par: [E, A]
templates:
  Cheese:
    shape: [cylinder, 0.5, 0.4]
    color: "ffec27"
  Robot:
    shape: [cylinder, 0.5, 0.3]
    color: "442434"
    on_collision: "(if (Cheese #0) (seq (destroy #0) (reward 1.0) (create Cheese)))"
    sensors:
      goal: "(closest self Cheese all)"
      s: "(sees self goal)"
    functions: [raydist, gap]
    patterns:
      - "(== none goal)"
      - "(dir goal)"
    policy: "(go (dir self))"
setup:
  - "(create Cheese)"
  - "(create Robot)"
policies:
  # seeing the goal, go to it; facing a wall, turn left; else take the open direction best aligned with the goal
  reference: "(if s (goto goal) (if (< (raydist (dir self)) 0.5) (go (left (dir self))) (go (maxDirection (* (raydist #0) (alignment #0 (to goal)))))))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(if (< constant (x2 (raydist (dir self)))) (goto goal) (if (< (distance self goal) (x2 (raydist (to goal)))) (goto goal) (go (maxDirection (* (raydist #0) (* (alignment #0 (to goal)) (alignment #0 (- (right (to goal)) (from goal)))))))))"
