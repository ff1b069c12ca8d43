name: Hide
summary: A mouse stays out of a seeker's sight among the boxes of a cluttered room.
rules: |
  The mouse scores 1 for every frame in which the seeker (purple) cannot see
  it: a ray from the seeker's centre to the mouse's hits a box or a wall
  first. The seeker always hears roughly where the mouse is: while it cannot
  see the mouse it heads for it through the clutter, taking the most open
  direction that leads toward the mouse; once it sees the mouse it runs
  straight at it. The seeker is slower than the mouse (3 m/s against 4 m/s).
  If the seeker touches the mouse it has found it and the episode ends, so
  the score is the number of hidden frames before that (3600 at most). The
  mouse starts at least 10 m from the seeker. Standing still lets the seeker
  walk round the box and find the mouse; running away in the open keeps the
  mouse in sight, and running into a corner ends the game; a mouse that
  keeps a box between itself and the seeker, and slips away round it when
  the seeker comes, stays hidden. `use` does nothing.
frames: 3600
seeds: 50
arena: {size: [24, 24]}
level:
  - boxes: {count: [7, 10], size: [[1, 3.5], [1, 3.5]], margin: 1.5}
objects:
  - name: mouse
    shape: cylinder
    radius: 0.4
    height: 0.6
    colour: "#8a8f99"
    character:
      speed: 4.0
      turn_rate: 270
      controller: policy
      sensors:
        seeker: {nearest: seeker}
      templates: [seeker]
  - name: seeker
    shape: cylinder
    radius: 0.5
    height: 1.2
    colour: "#7b3fb5"
    spawn: {away_from: {object: mouse, distance: 10}}
    character:
      speed: 3.0
      turn_rate: 180
      # not seeing the mouse: of the 16 directions, the one with the most
      # room (gap) weighted by cos^2 of half its angle to the mouse, i.e.
      # (alignment #0 (#0 + u))^2 with u the unit direction toward the mouse
      # ((- v (left (left u))) is v + u)
      controller:
        program: |-
          (if (== seen none)
              (go (maxDirection
                   (* (gap #0)
                      (* (alignment #0 (- #0 (left (left (maxDirection (alignment #0 (to heard)))))))
                         (alignment #0 (- #0 (left (left (maxDirection (alignment #0 (to heard)))))))))))
              (goto seen))
      sensors:
        seen: {nearest: mouse, visible: true}
        heard: {nearest: mouse}
events:
  - on: frame
    if:
      - hidden: {viewer: seeker, target: mouse}
    do:
      - reward: 1
  - on: contact
    between: [seeker, mouse]
    do:
      - end
reward_per_frame: 1
reference: >-
  (if (< (rundist (to seeker) seeker) (distance self seeker))
      (if (< (gap (dir self)) 2.5)
          (go (maxDirection (* (gap #0) (rundist #0 seeker))))
          (go (from seeker)))
      (goto none))
trivial: "(goto none)"
