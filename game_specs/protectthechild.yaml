# Ported from the original's games/ProtectTheChild.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (search "ProtectTheChild" (numSeeds 50) (maxLength 23)).
name: ProtectTheChild
summary: A parent keeps ten sweets away from a child who eats every sweet it reaches.
rules: |
  A 12x12 open arena holding a child, the parent (the player) and ten
  sweets, each on a random tile. The child is slow (speed 0.333) and always
  walks to its nearest free sweet; a child touching a free sweet eats it (the
  sweet is destroyed). A parent touching a sweet picks it up if its hands are
  empty; a held sweet is invisible to the child, and `use` drops it where the
  parent stands. Sweets and the parent are passable: nothing collides with
  them. Every frame the score goes up by the number of sweets still in
  existence (held ones included), 36000 at most. The episode always runs
  3600 frames. The parent senses the child (`child`), the sweet nearest to
  the child (`sweet`) and whether its hands are empty (`empty`); its search
  adds no functions.
arena: [12, 12]
frames: 3600
seeds: 50
search: {max_length: 23}
player: Parent
templates:
  Sweet:
    shape: [cylinder, 0.3, 0.2]
    color: "fff1e8"
    passable: true
    on_collision: |
      (if
        (Child #0) (destroy self)
        (Parent #0) (putOn self #0)
      )
  Child:
    shape: [sphere, 0.5]
    color: "065ab5"
    speed: 0.333
    sensors:
      sweet: "(closest self Sweet all)"
    policy: "(goto sweet)"
  Parent:
    shape: [capsule, 0.5, 1.6]
    color: "ab5236"
    passable: true
    on_use: "drop"
    sensors:
      child: "(closest self Child all)"
      sweet: "(closest child Sweet all)"
      empty: "(== none equipped)"
    patterns:
      - "(== none sweet)"
      - "(== none child)"
      - "(== child sweet)"
      - "(dir sweet)"
    policy: "(go (dir self))"
on_frame: "(reward (amount Sweet))"
setup:
  - "(create Child)"
  - "(create Parent)"
  - "(for 10 (create Sweet))"
policies:
  # fetch the sweet nearest the child; carrying it, veer round and away from the child's next sweet, and drop it once that sweet is nearer the child than the parent
  reference: "(if empty (goto sweet) (if (< (distance child sweet) (distance child self)) use (go (- (right (to sweet)) (to sweet)))))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(if empty (goto sweet) (if (< (distance self child) (distance child sweet)) (if (< (distance self sweet) (distance child sweet)) (go (from sweet)) (go (right (to sweet)))) use))"
    - "(if empty (goto sweet) (if (< (distance self child) (distance child sweet)) (go (- (right (to sweet)) (dir self))) use))"
    - "(if empty (goto sweet) (< constant (distance self child)) use (go (from child)))"
    - "(if empty (go (- (dir self) (from sweet))) (if (< (distance self child) (distance child sweet)) (go (- (left (dir self)) (to sweet))) use))"
