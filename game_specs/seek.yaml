# Ported from the original's games/Seek.lisp (mxgmn/BeyondTheGrid) and its games.lisp
# entry: (real "Seek" (numSeeds 50) (length 14) (maxLength 19)).
name: Seek
summary: A robot searches random walls for a hidden goal it can only see, again and again.
rules: |
  A 16x16 arena with eighteen random wall segments four tiles long, seven
  holes punched in them; every open region is joined to the others and the
  pockets that cannot be joined are filled in. A static goal (a template
  named Cheese) and the robot (the player) start on random tiles. The robot
  marks every tile it passes over as visited ("E"). A robot touching the goal
  scores 1, the goal is replaced by a new one on a random free tile, and
  every visited mark is cleared. The episode always runs 3600 frames. The
  robot senses the nearest goal it can see (`goal`, none when out of sight);
  its search adds tile (true where the tile at self + v is visited since the
  last find), raydist and gap.
arena: [16, 16]
frames: 3600
seeds: 50
search: {length: 14, max_length: 19}
player: Robot
level:
  - for: 18
    do: [{apply: [AAAA/AAAA, AAAA/WWWW]}]
  - for: 7
    do: [{apply: [WWW, WAW]}]
  - markov: [[AW/WA, AA/WA]]
  - apply: [AA, EE]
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
    on_frame: '(changeTileTo "E")'
    on_collision: '(if (Cheese #0) (seq (destroy #0) (reward 1.0) (create Cheese) (par "E" "G")))'
    sensors:
      goal: {expr: "(closest self Cheese allVisible)", visual: true}
    functions: [tile, raydist, gap]
    patterns:
      - "(dir goal)"
    policy: "(if (tile (to goal)) (go (- (maxDirection (gap #0)) (maxDirection (* (raydist #0) (gap (left (- (to goal) #0))))))) (goto goal))"
setup:
  - "(create Cheese)"
  - "(create Robot)"
policies:
  # a goal in sight: go to it; visited ground just ahead: turn toward a depth edge, leaning left; else keep to open ground near the heading
  reference: "(if (== none goal) (if (tile (dir self)) (go (+ (maxDirection (gap #0)) (left (dir self)))) (go (maxDirection (* (raydist #0) (alignment #0 (dir self)))))) (goto goal))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
    - "(if (== none goal) (go (maxDirection (gap #0))) (go (to goal)))"
