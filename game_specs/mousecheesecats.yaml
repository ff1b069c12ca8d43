# Ported from the original's games/MouseCheeseCats.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (real "MouseCheeseCats" (numSeeds 5) (length 17) (maxLength 20)).
name: MouseCheeseCats
summary: A mouse eats cheese after cheese among ten cats that take turns chasing it and wandering.
rules: |
  A 9x9 open arena. The mouse (the player) starts at the centre, ten cats 4
  tiles from the centre in random directions, and one cheese lies on a random
  free tile. The cats run the MouseCats cycle: five seconds chasing the mouse
  (goto), five seconds wandering (a fresh random direction every frame), each
  from a random point of the cycle; they are slower than the mouse (speed 0.8
  against 1.0). A mouse touching the cheese eats it: +1, and a new cheese
  appears on a random free tile. A cat touching the mouse does 1 damage, which
  destroys the mouse and ends the episode. The mouse senses the nearest cheese
  (`cheese`) and the nearest cat (`cat`); its search adds turn, raydist and
  rundist.
arena: [9, 9]
frames: 3600
seeds: 5
search: {length: 17, max_length: 20}
player: Mouse
templates:
  Cheese:
    shape: [cylinder, 0.3, 0.2]
    color: "ffec27"
    on_collision: "(if (Mouse #0) (seq (destroy self) (reward 1.0) (create Cheese)))"
  Mouse:
    shape: [sphere, 0.3]
    color: "fff1e8"
    on_collision: "(if (Cat #0) (damage self 1.0 #0))"
    sensors:
      cheese: "(closest self Cheese all)"
      cat: "(closest self Cat all)"
    functions: [turn, raydist, rundist]
    patterns:
      - "(== none cat)"
      - "(== none cheese)"
      - "(== cheese cat)"
      - "(dir cheese)"
    policy: "(if (< (rundist (dir self) Cat) (rundist (to cheese) Cheese)) (if (< constant (x2 (raydist (to cat)))) (go (maxDirection (rundist #0 Cat))) (go (from cheese))) (if (< constant (raydist (from cheese))) (goto cheese) (go (- (maxDirection (raydist #0)) (to cheese)))))"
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
  - "(position (create Mouse) 0 0)"
  - "(for 10 (position (create Cat) (* 4 randomDirection)))"
  - "(create Cheese)"
policies:
  # go for the cheese when cats cannot intercept before it is reached; otherwise run the way cats take longest to intercept
  reference: "(if (< (rundist (to cheese) Cat) (distance self cheese)) (go (maxDirection (rundist #0 Cat))) (go (to cheese)))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(go (dir self))"
    - "(if (< (raydist (left (dir cat))) (raydist (left (- (to cat) (dir self))))) (goto cheese) (go (right (maxDirection (raydist #0)))))"
