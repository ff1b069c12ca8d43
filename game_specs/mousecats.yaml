# Ported from the original's games/MouseCats.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (real "MouseCats" (numSeeds 50) (length 17) (maxLength 23)).
name: MouseCats
summary: A mouse survives as long as it can among twelve cats that take turns chasing it and wandering.
rules: |
  A 9x9 open arena (the checkered floor is decoration). The mouse (the player)
  starts at the centre; twelve cats start 4 tiles from the centre, each in a
  random direction. A cat is a little bigger than the mouse and slower (speed
  0.8 against 1.0, so 1.92 against 2.4 tiles a second), and runs a
  five-second cycle: each cat's timer starts at a random point of a
  ten-second span, and every time it runs out the cat switches between
  chasing the mouse (goto) and wandering (a fresh random direction every
  frame). A cat touching the mouse does 1 damage, which destroys the mouse
  and ends the episode. The score is 1 for every frame the mouse is alive,
  3600 at most. The mouse senses its nearest cat (`cat`); its search adds
  raydist, turn and rundist.
arena: [9, 9]
frames: 3600
seeds: 50
search: {length: 17, max_length: 23}
player: Mouse
level:
  - apply: [GG/GG, EG/GE]
  - markov: [[EG/GG, EG/GE]]
templates:
  Mouse:
    speed: 1.0
    shape: [sphere, 0.3]
    color: "fff1e8"
    on_collision: "(if (Cat #0) (damage self 1.0 #0))"
    sensors:
      cat: "(closest self Cat all)"
    functions: [raydist, turn, rundist]
    patterns:
      - "(== none cat)"
    policy: "(if (< constant (rundist (dir self) Cat)) (go (- (left (maxDirection (rundist #0 Cat))) (maxDirection (raydist (left (- (dir cat) #0)))))) (if (< (raydist (dir self)) (x2 (raydist (to cat)))) (if (< constant (rundist (to cat) Cat)) (goto cat) (go (maxDirection (rundist #0 Cat)))) (go (dir self))))"
  Cat:
    shape: [sphere, 0.4]
    color: "ff6c24"
    speed: 0.8
    sensors:
      prey: "(closest self Mouse all)"
    let:
      timer: "(uniform 0 600)"
      chase: "true"
    policy: |
      (seq
        (-= timer 1.0)
        (if (< timer 0.0) (seq (= timer 300.0) (= chase (not chase))))
        (if
          (and chase (!= none prey)) (goto prey)
          (go randomDirection)
        )
      )
on_frame: "(foreach Mouse (reward 1.0))"
setup:
  - "(position (create Mouse) 0 0)"
  - "(for 12 (position (create Cat) (* 4.0 randomDirection)))"
policies:
  # keep running straight while no cat can intercept within 2.5; otherwise turn the way cats take longest to intercept, away from the nearest cat
  reference: "(if (< constant (rundist (dir self) Cat)) (go (dir self)) (go (maxDirection (* (rundist #0 Cat) (alignment #0 (from cat))))))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
    - "(if (< 3.0 (distance self cat)) (go (left (- dir (dir cat)))) (go (maxDirection (rundist #0 Cat))))"
