# Ported from the original's games/Lawnmower.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (real "Lawnmower" (numSeeds 50) (length 18) (maxLength 25)).
name: Lawnmower
summary: A robot mows as much of the lawn as it can among random walls.
rules: |
  A 12x12 lawn with seven random wall segments four tiles long, four holes
  punched in them; every open region is joined to the others and the pockets
  that cannot be joined are filled in. The robot (the player) starts on a
  random tile. Every frame it changes the grass tile under its centre to
  earth ("E", mowed); each tile mowed for the first time scores 1. The
  episode always runs 3600 frames. The robot has no sensors; its search adds
  tile (true where the tile at self + v is already mowed) and raydist.
arena: [12, 12]
frames: 3600
seeds: 50
search: {length: 18, max_length: 25}
player: Robot
level:
  - for: 7
    do: [{apply: [AAAA/AAAA, AAAA/WWWW]}]
  - for: 4
    do: [{apply: [WWW, WAW]}]
  - markov: [[AW/WA, AA/WA]]
  - apply: [AA/AA, EE/EE]
  - markov: [[EA, EE], [EWA, EEE]]
  - par: [A, S]
  - par: [E, A]
templates:
  Robot:
    shape: [cylinder, 0.5, 0.3]
    color: "ff6c24"
    functions: [tile, raydist]
    on_frame: '(if (changeTileTo "E") (reward 1.0))'
    policy: "(if (tile (maxDirection (raydist #0))) (go (left (- (maxDirection (* (raydist #0) (alignment #0 (left (dir self))))) (dir self)))) (if (tile (dir self)) (go (dir self)) (go (maxDirection (raydist #0)))))"
setup:
  - "(create Robot)"
policies:
  # at a wall, turn toward the most room; with mowed grass ahead, turn to an unmowed side (left first), or to the most room if both are mowed; else drive straight
  reference: "(if (< (raydist (dir self)) 0.2) (go (+ (maxDirection (raydist #0)) (left (dir self)))) (if (tile (dir self)) (if (tile (left (dir self))) (if (tile (right (dir self))) (go (maxDirection (raydist #0))) (go (right (dir self)))) (go (left (dir self)))) (go (dir self))))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
    - "(if (tile (dir self)) (go (maxDirection (* (raydist #0) (alignment #0 (dir self))))) (go (- (maxDirection (raydist (left (- (dir self) #0)))) (dir self))))"
