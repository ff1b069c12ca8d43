# Ported from the original's games/Vacuum.lisp (mxgmn/BeyondTheGrid) and its games.lisp
# entry: (real "Vacuum" (numSeeds 50) (length 20) (maxLength 29)).
name: Vacuum
summary: A robot vacuum cleans as much of the floor as it can among random walls, without knowing where it has been.
rules: |
  A 12x12 floor with seven random wall segments four tiles long, four holes
  punched in them; every open region is joined to the others and the pockets
  that cannot be joined are filled in (the same generator as Lawnmower's).
  The robot (the player) starts on a random tile. Every frame it changes the
  tile under its centre to "E" (cleaned); each tile cleaned for the first
  time scores 1. The episode always runs 3600 frames. The robot has no
  sensors and, unlike the lawnmower, no `tile`: its search adds raydist only,
  so it cleans by wall-following.
arena: [12, 12]
frames: 3600
seeds: 50
search: {length: 20, max_length: 29}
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
    functions: [raydist]
    on_frame: '(if (changeTileTo "E") (reward 1.0))'
    policy: "(if (< (x2 constant) (raydist (dir self))) (go (- (left (dir self)) (maxDirection (* (raydist (left (- #0 (dir self)))) (raydist (left (- (dir self) #0))))))) (go (- (maxDirection (* (raydist #0) (* (alignment #0 (left (dir self))) (raydist (left (- (dir self) #0)))))) (dir self))))"
setup:
  - "(create Robot)"
policies:
  # ours: straight ahead until a wall is within 0.3, then toward the most open direction bent a quarter turn left (min 25 / mean 57 over the 50 seeds, below the original file's 41 / 65)
  reference: "(if (< (raydist (dir self)) 0.3) (go (+ (maxDirection (raydist #0)) (left (dir self)))) (go (dir self)))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
