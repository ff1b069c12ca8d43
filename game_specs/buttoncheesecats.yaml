name: ButtonCheeseCats
summary: A mouse presses a button to make cheese appear and eats it, while cats hunt it.
rules: |
  Pressing use within 1 m of the red button makes one cheese appear at a
  random free place within 8 m of the button (at most one press every
  quarter second; at most 40 cheeses at once). Touching a cheese eats it: 1
  point. `use` coasts (the mouse cannot stop to press), so pressing means
  circling the button. Two cats (orange) hunt the mouse: each runs straight
  at it. The cats are slower than the mouse (2.2 m/s against 4 m/s) and turn
  more slowly. A cat touching the mouse catches it: the mouse loses 1 point
  and starts again at a random place at least 8 m from every cat (a second
  catch counts only a second later). The episode runs the whole minute; the
  score is cheese eaten minus catches, and can be negative. Round pillars
  stand on the floor. The ButtonCheese plan (press, then sweep up the
  cheese) still pays, but the cats come to the button and the cheese around
  it: a good mouse presses and eats while the cats are far, and runs when
  one comes closer than what it is going for.
frames: 3600
seeds: 50
arena: {size: [24, 24]}
level:
  - pillars: {count: [3, 6], radius: [0.5, 1.2], margin: 1.5}
objects:
  - name: mouse
    shape: cylinder
    radius: 0.4
    height: 0.6
    colour: "#8a8f99"
    spawn: {away_from: {object: cat, distance: 8}}
    character:
      speed: 4.0
      turn_rate: 270
      controller: policy
      sensors:
        cat: {nearest: cat}
        button: {nearest: button}
        cheese: {nearest: cheese}
      templates: [cat, cheese]
  - name: button
    shape: cylinder
    radius: 0.6
    height: 0.3
    colour: "#d8342c"
    body: static
    spawn: {clearance: 1.5}
  - name: cat
    shape: cylinder
    radius: 0.5
    height: 0.8
    colour: "#e07b28"
    count: 2
    spawn: {away_from: [{object: mouse, distance: 10}, {object: button, distance: 6}]}
    character:
      speed: 2.2
      turn_rate: 180
      controller:
        program: (goto mouse)
      sensors:
        mouse: {nearest: mouse}
  - name: cheese
    shape: cylinder
    radius: 0.3
    height: 0.3
    colour: "#f4d03f"
    body: ghost
    rays: true
    count: 0
    pool: 40
    spawn: {near: {object: button, distance: 8}}
events:
  - on: use
    by: mouse
    near: {object: button, within: 1.0}
    cooldown: 15
    do:
      - spawn: cheese
  - on: contact
    between: [mouse, cheese]
    do:
      - despawn: b
      - reward: 1
  - on: contact
    between: [mouse, cat]
    cooldown: 60
    do:
      - reward: -1
      - respawn: a
reward_per_frame: 40
reference: >-
  (if (< (distance self cat) (x2 2.5))
      (if (< (distance self cheese) (distance self cat))
          (go (to cheese))
          (if (< (distance self button) (distance self cat))
              (if (< (distance self button) 2.5) use (goto button))
              (go (from cat))))
      (if (< (distance self cheese) (x2 2.5))
          (goto cheese)
          (if (< (distance self button) 2.5) use (goto button))))
trivial: >-
  (if (< (distance self cheese) (x2 2.5))
      (goto cheese)
      (if (< (distance self button) 2.5) use (goto button)))
