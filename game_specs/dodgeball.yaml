name: Dodgeball
summary: Pick up a ball, throw it, hit a moving target.
rules: |
  Three balls lie on the floor of a hall with a few crates. Pressing use
  within 0.5 m of a free ball while holding nothing picks it up; pressing use
  while holding one throws it straight ahead at 14 m/s. A thrown ball is a
  real rigid body: it flies along the floor, bounces off walls and crates,
  and slows down. Every time a ball moving faster than 4 m/s strikes the
  target (a wandering dummy) the thrower scores 1, and that ball is taken
  away and put down somewhere else, at least 4 m from the player, to be
  fetched again. Throwing blind scores little: a good policy
  fetches the nearest ball, turns to face the target, and throws from close
  enough to hit. `rundist` along the facing tells whether the target is
  straight ahead. One minute.
frames: 3600
seeds: 50
arena: {size: [20, 14]}
level:
  - boxes: {count: [2, 4], size: [[0.8, 2], [0.8, 2]], margin: 2.0}
objects:
  - name: player
    shape: cylinder
    radius: 0.45
    height: 1.0
    colour: "#3b6fd4"
    character:
      speed: 4.0
      turn_rate: 270
      controller: policy
      sensors:
        ball: {nearest: ball, free: true}
        target: {nearest: target}
        empty: {empty: true}
      templates: [target, ball]
  - name: target
    shape: cylinder
    radius: 0.6
    height: 1.2
    colour: "#e67e22"
    spawn: {away_from: {object: player, distance: 6}}
    character:
      speed: 2.0
      turn_rate: 180
      controller: {builtin: wander, turn_every: [40, 160], avoid: 2.0}
  - name: ball
    shape: sphere
    radius: 0.25
    colour: "#c0392b"
    body: dynamic
    mass: 0.4
    friction: 0.2
    restitution: 0.6
    damping: 0.4
    count: 3
    spawn: {away_from: {object: player, distance: 4}}
events:
  - on: use
    by: player
    near: {object: ball, within: 0.5}
    if: [{holding: {who: actor, what: nothing}}]
    do: [pickup]
  - on: use
    by: player
    if: [{holding: {who: actor, what: ball}}]
    do: [{throw: {who: actor, speed: 14}}]
  - on: contact
    between: [ball, target]
    if: [{speed_above: {of: a, value: 4}}]
    do: [{reward: 1}, {respawn: a}]
reward_per_frame: 3
reference: >-
  (if empty
      (if (< (distance self ball) 2.5)
          use
          (if (< (gap (dir self)) 2.5) (go (right (dir self))) (goto ball)))
      (if (< (rundist (dir self) target) (x2 (x2 2.5))) use (goto target)))
trivial: "(if (< (distance self ball) 2.5) use (goto ball))"
