# Ported from the original's games/Dodgeball.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (real "Dodgeball" (numSeeds 10) (length 16) (maxLength 22)).
name: Dodgeball
summary: A thrower picks up the ball and hits a wandering citizen with it, again and again.
rules: |
  A 12x12 open arena holding one ball, a citizen and the thrower (the
  player), each on a random tile. The citizen wanders like Chase's target (a
  coin at birth picks its veer from walls less than 1 tile ahead; otherwise a
  fresh random direction every frame). A ball touching the thrower is picked
  up if the thrower's hands are empty; `use` throws the held ball along the
  facing from head height, and the thrower is stunned for 15 frames. The ball
  flies a few tiles under gravity, bounces and stops; it flies through
  characters and bounces off the arena edges. Every time the ball starts
  touching the citizen the score goes up by 1, moving or resting, so the
  citizen walking into a ball on the floor scores too. The episode always
  runs 3600 frames. The thrower senses the citizen (`target`), the free ball
  (`ball`, none while held) and whether the citizen is the first thing
  straight ahead (`targetAhead`); its search adds aligned.
arena: [12, 12]
frames: 3600
seeds: 10
search: {length: 16, max_length: 22}
player: Thrower
templates:
  Ball:
    shape: [sphere, 0.4]
    color: "fff1e8"
    on_collision: |
      (if
        (Citizen #0) (reward 1.0)
        (Thrower #0) (putOn self #0)
      )
  Citizen:
    shape: [capsule, 0.5, 1.5]
    color: "ab5236"
    let:
      r: "coin"
    policy: "(if (< (raydist dir) 1.0) (if r (go left) (go right)) (go randomDirection))"
  Thrower:
    shape: [capsule, 0.4, 1.3]
    color: "065ab5"
    speed: 0.9
    on_use: "(throw self dir)"
    sensors:
      target: "(closest self Citizen all)"
      ball: "(closest self Ball all)"
      targetAhead: "(== target (beamcast dir))"
    functions: [aligned]
    patterns:
      - "(dir ball)"
      - "(== none target)"
      - "(== target ball)"
    policy: "(if (aligned (to target) (to ball)) (if (< (x2 constant) (distance target ball)) (if targetAhead (go (left (- (to target) (dir self)))) use) (goto ball)) (if (< constant (distance target ball)) (if targetAhead use (goto target)) (go (- (left (to ball)) (from ball)))))"
setup:
  - "(create Ball)"
  - "(create Citizen)"
  - "(create Thrower)"
policies:
  # fetch the free ball; holding it, head for where the citizen is going and throw when it is first ahead within 2
  reference: "(if (== none ball) (if (and targetAhead (< (distance self target) 2)) use (go (+ (to target) (dir target)))) (go (to ball)))"
  trivial: "(go (dir self))"
  original_alternatives:
    - "(if (== none ball) use (go (to ball)))"
    - "(if targetAhead (go (dir target)) (if (== none ball) (if (< 0.75 (distance self target)) (goto target) use) (goto ball)))"
