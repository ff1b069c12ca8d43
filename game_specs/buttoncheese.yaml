name: ButtonCheese
summary: A mouse presses a button to make cheese appear, and eats the cheese.
rules: |
  Pressing use within 1 m of the red button makes one cheese appear at a
  random free place within 8 m of the button (at most one press every
  quarter second; at most 40 cheeses at once). Touching a cheese eats it:
  1 point. Nothing else scores. `use` coasts (the mouse cannot stop to
  press), so pressing means circling the button. Running back and forth
  between button and each cheese wastes time: pressing many times, then
  sweeping up the cheese, pays better.
frames: 3600
seeds: 50
arena: {size: [24, 24]}
level:
  - boxes: {count: [2, 5], size: [[1, 3], [1, 3]], margin: 1.5}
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
        button: {nearest: button}
        cheese: {nearest: cheese}
  - name: button
    shape: cylinder
    radius: 0.6
    height: 0.3
    colour: "#d8342c"
    body: static
    spawn: {away_from: {object: mouse, distance: 6}, clearance: 1.5}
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
reference: >-
  (if (< (distance self cheese) (x2 2.5))
      (goto cheese)
      (if (< (distance self button) 2.5) use (goto button)))
trivial: "(if (< (distance self button) 2.5) use (goto button))"
