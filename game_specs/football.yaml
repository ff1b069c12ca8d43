name: Football
summary: Three players a side, a physical ball, two goals, three minutes; the score is the goal difference.
rules: |
  Red (the policy under test, driving all three red players, each from its
  own point of view) plays blue (a scripted team) on a 30 x 18 m pitch with
  a goal mouth 3 m wide in the middle of each end wall (`mygoal` and
  `theirgoal` are markers at the middle of the two goal mouths). Pressing use within
  0.4 m of the ball kicks it at 12 m/s along the kicker's facing (at most
  one kick per player every 10 frames); players also push the ball and
  each other just by running into them. When the ball is wholly over a goal
  line, the team defending that goal loses a point and the other team gains
  one, and everyone returns to the kick-off positions (the ball's spot
  near the centre differs from seed to seed). Kicks of the ball in the
  same frame add up. A ball that reaches a side line, or an end line
  outside the goal mouth, is put back in play at a random spot near the
  centre (so it cannot be pinned in a corner). The score is red's
  goals minus blue's after three minutes. `amAttacker` is true for the
  player of a team nearest the ball, so one program can give roles to its
  players.
frames: 10800
seeds: 5
arena: {size: [34, 18]}
level:
  - walls:
      - [-15, -9, -15, -1.5]
      - [-15, 1.5, -15, 9]
      - [15, -9, 15, -1.5]
      - [15, 1.5, 15, 9]
      - [-17, -1.5, -15, -1.5]
      - [-17, 1.5, -15, 1.5]
      - [15, -1.5, 17, -1.5]
      - [15, 1.5, 17, 1.5]
  - posts: [[-15, -9, 2], [-15, 9, 2], [15, -9, 2], [15, 9, 2]]   # round off the corners
objects:
  - name: red
    shape: cylinder
    radius: 0.45
    height: 1.0
    colour: "#d33a2c"
    team: red
    count: 3
    spawn: {at: [[-4, 0], [-9, 4], [-9, -4]], facing: [1, 0]}
    character:
      speed: 4.0
      turn_rate: 270
      controller: policy
      sensors: &player_sensors
        ball: {nearest: ball}
        mygoal: {nearest: [red_mouth, blue_mouth], team: own}
        theirgoal: {nearest: [red_mouth, blue_mouth], team: other}
        teammate: {nearest: [red, blue], team: own}
        opponent: {nearest: [red, blue], team: other}
        amAttacker: {attacker: ball}
  - name: blue
    shape: cylinder
    radius: 0.45
    height: 1.0
    colour: "#2e6fd8"
    team: blue
    count: 3
    spawn: {at: [[4, 0], [9, 4], [9, -4]], facing: [-1, 0]}
    character:
      speed: 4.0
      turn_rate: 270
      controller:
        program: >-
          (if amAttacker (if (< (distance self ball) 2.5) (if (aligned (dir self) (to theirgoal)) use (goto theirgoal)) (goto ball)) (if (< (distance self mygoal) (x2 (x2 2.5))) (goto ball) (goto mygoal)))
      sensors: *player_sensors
  - name: ball
    shape: sphere
    radius: 0.3
    colour: "#f4f4f4"
    body: dynamic
    mass: 0.45
    friction: 0.1
    restitution: 0.7
    damping: 0.05
    spawn: {region: [-1.5, -3, 1.5, 3]}
  - name: sideline
    shape: cuboid
    size: [30, 0.4, 1]
    colour: "#dfe6d8"
    body: ghost
    count: 2
    spawn: {at: [[0, 8.8], [0, -8.8]]}
  - name: endline
    shape: cuboid
    size: [0.4, 7.5, 1]
    colour: "#dfe6d8"
    body: ghost
    count: 4
    spawn: {at: [[-14.8, 5.25], [-14.8, -5.25], [14.8, 5.25], [14.8, -5.25]]}
  - name: red_goal
    shape: cuboid
    size: [1.4, 3, 1]
    colour: "#f5b7b1"
    body: ghost
    team: red
    spawn: {at: [-16.3, 0]}
  - name: blue_goal
    shape: cuboid
    size: [1.4, 3, 1]
    colour: "#aed6f1"
    body: ghost
    team: blue
    spawn: {at: [16.3, 0]}
  - name: red_mouth
    shape: cylinder
    radius: 0.2
    colour: "#d33a2c"
    body: ghost
    team: red
    spawn: {at: [-14.6, 0]}
  - name: blue_mouth
    shape: cylinder
    radius: 0.2
    colour: "#2e6fd8"
    body: ghost
    team: blue
    spawn: {at: [14.6, 0]}
events:
  - on: contact
    between: [ball, sideline]
    do: [{respawn: a}]
  - on: contact
    between: [ball, endline]
    do: [{respawn: a}]
  - on: use
    by: [red, blue]
    near: {object: ball, within: 0.4}
    cooldown: 10
    do: [{kick: {object: target, speed: 12}}]
  - on: contact
    between: [ball, red_goal]
    do:
      - reward: {amount: 1, of: b, team: other}
      - reward: {amount: -1, of: b, team: own}
      - kickoff
  - on: contact
    between: [ball, blue_goal]
    do:
      - reward: {amount: 1, of: b, team: other}
      - reward: {amount: -1, of: b, team: own}
      - kickoff
reward_per_frame: 1
reference: >-
  (if (< (distance self ball) 2.5)
      (if (aligned (dir self) (to theirgoal)) use (goto theirgoal))
      (goto ball))
trivial: "(go (dir self))"
