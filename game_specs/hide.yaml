# Ported from the original's games/Hide.lisp (mxgmn/BeyondTheGrid) and its games.lisp
# entry: (real "Hide" (numSeeds 50) (length 13) (maxLength 19)).
name: Hide
summary: A ghost keeps out of a citizen's sight among random walls.
rules: |
  A 16x16 arena with twelve random wall segments five tiles long, five holes
  punched in them; every open region is joined to the others and the pockets
  that cannot be joined are filled in. The citizen and the ghost (the player)
  start on random tiles. The citizen is slower (speed 0.6 against 1.0) and
  always knows where the ghost is: when it sees the ghost it walks to it,
  otherwise it steers toward the open direction (a depth edge, `gap`) best
  aligned both with its own facing and with the ghost. The score is 1 for
  every frame in which the citizen does not see the ghost; nothing happens
  when they touch, and the episode always runs 3600 frames. The ghost senses
  the nearest citizen it can see (`citizen`, none when hidden); its search
  adds raydist, gap and turn.
arena: [16, 16]
frames: 3600
seeds: 50
search: {length: 13, max_length: 19}
player: Ghost
level:
  - for: 12
    do: [{apply: [AAAAA/AAAAA, AAAAA/WWWWW]}]
  - for: 5
    do: [{apply: [WWW, WAW]}]
  - markov: [[AW/WA, AA/WA]]
  - apply: [AA/AA, EE/EE]
  - markov: [[EA, EE], [EWA, EEE]]
  - par: [A, S]
  - par: [E, A]
templates:
  Citizen:
    shape: [capsule, 0.45, 1.5]
    color: "ab5236"
    speed: 0.6
    sensors:
      ghost: "(closest self Ghost all)"
    policy: "(if (sees self ghost) (goto ghost) (go (- (maxDirection (* (gap #0) (* (alignment #0 (dir self)) (alignment #0 (to ghost))))) (dir self))))"
  Ghost:
    shape: [capsule, 0.45, 1.2]
    color: "fff1e8"
    sensors:
      citizen: "(closest self Citizen allVisible)"
    functions: [raydist, gap, turn]
    patterns:
      - "(dir citizen)"
    policy: "(if (< constant (x2 (raydist (left (- (dir self) (to citizen)))))) (go (- (maxDirection (* (gap #0) (raydist (left (- #0 (dir self)))))) (from citizen))) (go (- (maxDirection (* (gap #0) (raydist (left (- (dir self) #0))))) (from citizen))))"
on_frame: "(foreach Citizen (foreach Ghost (if (not (sees #0 #1)) (reward 1.0))))"
setup:
  - "(create Citizen)"
  - "(create Ghost)"
policies:
  # hidden, drift toward depth edges near the heading; seen, go to the depth edge with the most room
  reference: "(if (== none citizen) (go (maxDirection (* (gap #0) (alignment #0 (dir self))))) (go (maxDirection (* (gap #0) (raydist #0)))))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
    - "(if (!= citizen none) (go (maxDirection (* (gap #0) (alignment (from citizen) #0)))) (go dir))"
    - "(go (maxDirection (* (raydist #0) (* (gap #0) (* (alignment #0 (dir self)) (alignment #0 (- (dir self) (to citizen))))))))"
    - "(if (< f075 (distance self citizen)) (go (maxDirection (* (gap #0) (alignment #0 (dir self))))) (go (left (dir self))))"
