# Ported from the original's games/ButtonCheeseCats.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (real "ButtonCheeseCats" (numSeeds 5) (maxLength 18)).
name: ButtonCheeseCats
summary: A mouse bumps a button to make cheese appear, and eats it, while two cats take turns chasing it and wandering.
rules: |
  A 9x9 open arena (the checkered floor is decoration) with a button at the
  centre; the mouse (the player) starts at (1, 0), touching it, and two cats
  start 4 tiles from the centre in random directions. Every time anything
  starts touching the button, cats included, a cheese appears on a random
  free tile; a touch counts once. A mouse touching a cheese eats it: +1. The
  cats run the MouseCats cycle: five seconds chasing the mouse, five seconds
  wandering, slower than the mouse (speed 0.8 against 1.0). A cat touching
  the mouse does 1 damage, which destroys the mouse and ends the episode.
  There is no `use`. The mouse senses the nearest cheese (`cheese`), the
  button (`button`), the nearest cat (`cat`) and whether it is touching the
  button (`n`); its search adds raydist, turn and rundist.
arena: [9, 9]
frames: 3600
seeds: 5
search: {max_length: 18}
player: Mouse
level:
  - apply: [GG/GG, EG/GE]
  - markov: [[EG/GG, EG/GE]]
templates:
  Cheese:
    shape: [cylinder, 0.3, 0.2]
    color: "ffec27"
  Button:
    shape: [cylinder, 0.4, 0.25]
    color: "ff004d"
    on_collision: "(create Cheese)"
  Mouse:
    shape: [sphere, 0.3]
    color: "fff1e8"
    on_collision: |
      (if
        (Cheese #0) (seq (destroy #0) (reward 1.0))
        (Cat #0) (damage self 1.0 #0)
      )
    sensors:
      cheese: "(closest self Cheese all)"
      button: "(closest self Button all)"
      cat: "(closest self Cat all)"
      n: "(near self button)"
    functions: [raydist, turn, rundist]
    patterns:
      - "(== none button)"
      - "(== none cat)"
      - "(== cheese button)"
      - "(== button cat)"
      - "(== cheese cat)"
      - "(dir button)"
      - "(dir cheese)"
    # the file holds two active policies, (go (dir self)) and this one; the later wins
    policy: "(if (< constant (distance self cheese)) (if n (go (dir cat)) (go (maxDirection (rundist #0 Cat)))) (goto cheese))"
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
setup:
  - "(position (create Button) 0 0)"
  - "(position (create Mouse) 1 0)"
  - "(for 2 (position (create Cat) (* 4 randomDirection)))"
policies:
  # eat a cheese within 2.5; otherwise run where cats take longest to intercept, away from the nearest cat (cats bumping the button make the cheese)
  reference: "(if (< constant (distance self cheese)) (go (maxDirection (* (rundist #0 Cat) (alignment #0 (from cat))))) (goto cheese))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
    - "(if (== none cheese) (go (- (maxDirection (rundist #0 Cat)) (to cat))) (if (< (rundist (from cheese) Cheese) (x2 (raydist (left (- (dir self) (to cheese)))))) (if (< (x2 constant) (raydist (right (to cheese)))) (go (right (to cheese))) (goto cheese)) (if (< (distance self button) (raydist (from cheese))) (goto cheese) (go (right (dir cat))))))"
    - "(if (< (raydist (dir self)) (x2 (distance self cat))) (if n (goto cat) (goto button)) (go (from cat)))"
    - "(if (== none cheese) (go (- (maxDirection (rundist #0 Cat)) (to cat))) (if (< (rundist (from cheese) Cheese) (x2 (raydist (left (- (dir self) (to cheese)))))) (if (< (x2 constant) (raydist (right (to cheese)))) (go (right (to cheese))) (goto cheese)) (if (< (distance self button) (raydist (from cheese))) (goto cheese) (go (right (dir cat))))))"
