# Ported from the original's games/ButtonCheese.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (search "ButtonCheese" (numSeeds 50) (maxLength 19)).
name: ButtonCheese
summary: A mouse bumps a button to make cheese appear somewhere on the map, then eats it.
rules: |
  An 8x8 open arena holding the mouse (the player) and a button, both on
  random tiles. Every time the mouse starts touching the button a cheese
  appears on a random free tile anywhere on the map; a touch counts once, so
  the mouse presses again by moving off and bumping the button anew. There is
  no `use`, and no cap on the cheeses but the free tiles. A mouse touching a
  cheese eats it: +1. The episode always runs 3600 frames. The mouse senses
  the nearest cheese (`cheese`, required: a policy must read it), the button
  (`button`, required) and whether it is touching the button (`n`); its
  search adds raydist.
arena: [8, 8]
frames: 3600
seeds: 50
search: {max_length: 19}
player: Mouse
templates:
  Cheese:
    shape: [cylinder, 0.3, 0.2]
    color: "ffec27"
  Button:
    shape: [cylinder, 0.4, 0.25]
    color: "ff004d"
  Mouse:
    shape: [sphere, 0.3]
    color: "fff1e8"
    on_collision: |
      (if
        (Button #0) (create Cheese)
        (Cheese #0) (seq (destroy #0) (reward 1.0))
      )
    sensors:
      cheese: {expr: "(closest self Cheese all)", required: true}
      button: {expr: "(closest self Button all)", required: true}
      n: "(near self button)"
    functions: [raydist]
    patterns:
      - "(== none button)"
      - "(== button cheese)"
      - "(dir button)"
      - "(dir cheese)"
    policy: "(go dir)"
setup:
  - "(create Mouse)"
  - "(create Button)"
policies:
  # on the button, step off it (straight away, or along the wall on the side with more room); else eat a cheese within 3.5, or go press the button again
  reference: "(if n (if (< 0.5 (raydist (from button))) (go (from button)) (if (< (raydist (left (from button))) (raydist (right (from button)))) (go (right (from button))) (go (left (from button))))) (if (< (distance self cheese) 3.5) (goto cheese) (goto button)))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(if (== none cheese) (goto button) (goto cheese))"
    - "(go (maxDirection (* (raydist #0) (alignment #0 (to button)))))"
    - "(if n (if (< constant (raydist (right (dir self)))) (go (- (right (dir self)) (to button))) (go (left (to cheese)))) (if (< constant (distance self cheese)) (goto button) (goto cheese)))"
    - "(if (near self button) (go (right (to button))) (if (< (distance self button) (distance self cheese)) (goto button) (goto cheese)))"
    - "(if (< (distance self cheese) (x2 (distance self button))) (goto cheese) (if n (go (right (to button))) (goto button)))"
