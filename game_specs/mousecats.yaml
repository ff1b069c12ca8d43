name: MouseCats
summary: A mouse survives as long as it can while a pack of slower cats hunts it.
rules: |
  Three cats (orange) hunt the mouse (grey). The mouse is faster (4 m/s
  against 3.2 m/s) and turns more sharply, but the cats hunt as a pack: the
  cat nearest the mouse runs straight at it, the other two run for the point
  8 m ahead of the mouse along its facing, to cut it off. The mouse scores 1
  for every frame it survives. A cat touching the mouse catches it: the
  episode ends there, so the score is the number of frames survived (3600 at
  most). The mouse starts near the middle, the cats at least 10 m away; a few
  boxes stand on the floor. Fleeing straight away from the nearest cat ends
  in a wall or a corner where the pack closes in, and running laps along the
  walls often leads into the cats waiting ahead; a mouse that keeps its distance,
  turns aside before a wall and slips out between the cats survives. `use`
  does nothing.
frames: 3600
seeds: 50
arena: {size: [24, 24]}
level:
  - boxes: {count: [3, 6], size: [[1, 3], [1, 3]], margin: 1.5}
objects:
  - name: mouse
    shape: cylinder
    radius: 0.4
    height: 0.6
    colour: "#8a8f99"
    spawn: {region: [-4, -4, 4, 4]}
    character:
      speed: 4.0
      turn_rate: 270
      controller: policy
      sensors:
        cat: {nearest: cat}
      templates: [cat]
  - name: cat
    shape: cylinder
    radius: 0.5
    height: 0.8
    colour: "#e07b28"
    count: 3
    spawn: {away_from: {object: mouse, distance: 10}}
    character:
      speed: 3.2
      turn_rate: 180
      # the hunter (the cat nearest the mouse) runs at it; the others run for
      # the point 8 m ahead of the mouse: (to mouse) + 8 (dir mouse), where
      # (left (left v)) is -v, so (- u (left (left v))) is u + v
      controller:
        program: |-
          (if hunter
              (goto mouse)
              (go (- (- (- (- (- (- (- (- (to mouse)
                  (left (left (dir mouse)))) (left (left (dir mouse))))
                  (left (left (dir mouse)))) (left (left (dir mouse))))
                  (left (left (dir mouse)))) (left (left (dir mouse))))
                  (left (left (dir mouse)))) (left (left (dir mouse))))))
      sensors:
        mouse: {nearest: mouse}
        hunter: {attacker: mouse}
events:
  - on: frame
    do:
      - reward: 1
  - on: contact
    between: [mouse, cat]
    do:
      - end
reward_per_frame: 1
reference: >-
  (if (< (distance self cat) (x2 2.5))
      (if (< (gap (dir self)) 2.5)
          (go (maxDirection (* (gap #0) (rundist #0 cat))))
          (go (from cat)))
      (goto none))
trivial: "(go (from cat))"
