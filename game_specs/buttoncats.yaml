# Ported from the original's games/ButtonCats.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (real "ButtonCats" (numSeeds 5) (length 17) (maxLength 19)).
name: ButtonCats
summary: A mouse bumps a button again and again while five cats take turns chasing it and wandering.
rules: |
  A 9x9 open arena with a button at the centre. The mouse (the player) starts
  in the left part (x in [-4.5, -1]), five cats in the right part (x in
  [1, 4.5]). Every time anything starts touching the button, cats included,
  the score goes up by 1; a touch counts once, so the mouse presses again by
  moving off and bumping the button anew. The cats run the MouseCats cycle:
  five seconds chasing the mouse, five seconds wandering, each from a random
  point of the cycle, slower than the mouse (speed 0.8 against 1.0). A cat
  touching the mouse does 1 damage, which destroys the mouse and ends the
  episode. There is no `use`. The mouse senses the button (`button`), the
  nearest cat (`cat`) and whether it is touching the button (`n`); its search
  adds turn, raydist and rundist.
arena: [9, 9]
frames: 3600
seeds: 5
search: {length: 17, max_length: 19}
player: Mouse
templates:
  Button:
    shape: [cylinder, 0.4, 0.25]
    color: "ff004d"
    on_collision: "(reward 1.0)"
  Mouse:
    shape: [sphere, 0.3]
    color: "fff1e8"
    on_collision: "(if (Cat #0) (damage self 1.0 #0))"
    sensors:
      button: "(closest self Button all)"
      cat: "(closest self Cat all)"
      n: "(near self button)"
    functions: [turn, raydist, rundist]
    patterns:
      - "(== none button)"
      - "(== none cat)"
      - "(== button cat)"
      - "(dir button)"
    policy: "(if n (if (< constant (distance self cat)) (goto cat) (go (left (maxDirection (raydist (left (- (dir cat) #0))))))) (go (maxDirection (* (raydist #0) (* (rundist #0 Cat) (alignment #0 (- (to cat) (from button))))))))"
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
  - "(position (create Mouse) (uniform -4.5 -1.0) (uniform -4.5 4.5))"
  - "(for 5 (position (create Cat) (uniform 1.0 4.5) (uniform -4.5 4.5)))"
policies:
  # when a cat could intercept on the way to the button, run where cats take longest to catch it, away from the nearest; else bump the button, backing off after each touch
  reference: "(if (< (rundist (to button) Cat) 3) (go (maxDirection (* (rundist #0 Cat) (alignment #0 (from cat))))) (if n (go (from button)) (goto button)))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
