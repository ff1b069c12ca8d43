# Ported from the original's games/Football.lisp (mxgmn/BeyondTheGrid) and its
# games.lisp entry: (real "Football" (steps 10800) (numSeeds 5) (length 8) (maxLength 10)).
name: Football
summary: Five players carry, pass and shoot a ball into the opponents' goal against a scripted team of five.
rules: |
  A 28x20 open pitch with a goal at each end (solid 0.4x4 blocks at
  x = -13.8 and x = 13.8). Team A (pink, scripted) starts at random points of
  the left half, team B (blue: all five run the policy) of the right half,
  and the ball at the centre. A ball touching a player with empty hands is
  carried by that player; a carrier touching any other player fumbles (the
  ball is thrown in a random direction); `use` throws the carried ball along
  the facing (it flies, bounces and stops) and stuns the thrower for 15
  frames. The ball reaching GoalA (team A's goal, left) scores +1, reaching
  GoalB (team B's own, right) scores -1; after a goal the ball is replaced by
  a fresh one at the centre and every player is put back at a random point of
  its half. Team A's script: each player targets the loose ball, else a
  teammate carrying it, else an opponent carrying it; the one nearest the
  ball or the enemy carrier (or one the carrier faces) chases, the one
  nearest its own goal keeps it, the others keep away from teammates near the
  target; a carrier shoots with the goal ahead within 5, passes with a friend
  ahead, dodges a nearer enemy within 2.5, and otherwise dribbles to the goal.
  The episode runs 10800 frames. Team B senses the ball (`ball`, free only),
  its own goal (`home`), the goal to attack (`goal`), whether that goal
  (`goalAhead`) or a teammate (`friendAhead`) is the first thing ahead, and
  whether its hands are empty (`empty`); its search adds no functions.
arena: [28, 20]
frames: 10800
seeds: 5
search: {length: 8, max_length: 10}
player: PlayerB
templates:
  GoalA:
    shape: [cuboid, 0.4, 4, 2]
    color: "ff004d"
  GoalB:
    shape: [cuboid, 0.4, 4, 2]
    color: "065ab5"
  Ball:
    shape: [sphere, 0.5]
    color: "fff1e8"
    on_collision: |
      (if
        (or (PlayerA #0) (PlayerB #0))
        (putOn self #0)

        (or (GoalA #0) (GoalB #0))
        (seq
          (if (GoalA #0) (reward 1.0) (reward -1.0))
          ; A fresh ball clears its velocity after a goal.
          (destroy self)
          (position (create Ball) 0 0)
          (foreach PlayerA (position #1 (uniform -13 -1) (uniform -10 10)))
          (foreach PlayerB (position #1 (uniform 1 13) (uniform -10 10)))
        )
      )
  PlayerA:
    shape: [capsule, 0.5, 1.6]
    color: "ff77a8"
    on_use: "(throw self dir)"
    on_collision: "(if (and (or (PlayerA #0) (PlayerB #0)) (!= equipped none)) (throw self randomDirection))"
    sensors:
      a: "all"
      ball: "(closest self Ball a)"
      home: "(closest self GoalA a)"
      goal: "(closest self GoalB a)"
      goalAhead: "(== (beamcast dir) goal)"
      friendAhead: "(PlayerA (beamcast dir))"
      empty: "(== none equipped)"
      friend: "(closest self PlayerA a)"
      enemy: "(closest self PlayerB a)"
      teamLeader: "(closest self (and (PlayerA #0) (Ball (equipped #0))) a)"
      enemyLeader: "(closest self (and (PlayerB #0) (Ball (equipped #0))) a)"
    let:
      target: "none"
    policy: |
      (seq
        ; Prefer the loose ball, then its carrier on either team.
        (= target ball)
        (if (== target none) (= target teamLeader))
        (if (== target none) (= target enemyLeader))
        (if
          empty
          (if
            (or (== (closest ball PlayerA all) self) (== (closest enemyLeader PlayerA all) self) (< (dotproduct (dir enemyLeader) (to enemyLeader)) 0.0))
            (goto target)

            (== (closest home PlayerA all) self)
            (if (near self home) (turn (to target)) (goto home))

            (< (distance self target) 5.0)
            (go (from friend))

            (goto target)
          )

          (and goalAhead (< (distance self goal) 5.0))
          use

          friendAhead
          use

          (and (< (distance self enemy) 2.5) (< (distance enemy goal) (distance self goal)))
          (go (+ (x2 (from enemy)) (to goal)))

          (goto goal)
        )
      )
  PlayerB:
    shape: [capsule, 0.5, 1.6]
    color: "29adff"
    on_use: "(throw self dir)"
    on_collision: "(if (and (or (PlayerA #0) (PlayerB #0)) (!= equipped none)) (throw self randomDirection))"
    sensors:
      a: "all"
      ball: "(closest self Ball a)"
      home: "(closest self GoalB a)"
      goal: "(closest self GoalA a)"
      goalAhead: "(== (beamcast dir) goal)"
      friendAhead: "(PlayerB (beamcast dir))"
      empty: "(== none equipped)"
    patterns:
      - "(== none home)"
      - "(== none goal)"
    # Defensive baseline policy.
    policy: "(if empty (if (< (distance self home) 3) (goto ball) (goto home)) (if goalAhead use (goto goal)))"
setup:
  - "(position (create GoalA) -13.8 0)"
  - "(position (create GoalB) 13.8 0)"
  - "(position (create Ball) 0 0)"
  - "(for 5 (create PlayerA))"
  - "(for 5 (create PlayerB))"
  - "(foreach PlayerA (position #0 (uniform -13 -1) (uniform -10 10)))"
  - "(foreach PlayerB (position #0 (uniform 1 13) (uniform -10 10)))"
policies:
  # defend: empty-handed, wait in the own goal and rush the loose ball once it is within 5 of it; carrying, run at the goal to attack and shoot when it is ahead
  reference: "(if empty (if (< (distance ball home) 5) (goto ball) (goto home)) (if goalAhead use (goto goal)))"
  trivial: "(go (dir self))"
  original_alternatives: []
