name: ButtonCats
summary: A mouse presses a button for points while cats hunt it.
rules: |
  Every press of use within 1 m of the red button scores 1 (at most one
  press every third of a second, 20 frames). `use` coasts (the mouse cannot
  stop to press), so pressing means circling the button and coming back to
  it. Three cats (orange) hunt the mouse: each runs straight at it. The cats
  are slower than the mouse (2.2 m/s against 4 m/s) and turn more slowly. A
  cat touching the mouse catches it: the mouse loses 5 points and starts
  again at a random place at least 8 m from every cat (a second catch counts
  only a second later). The episode runs the whole minute; the score is
  presses minus 5 per catch, and can be negative. Round pillars stand on the
  floor. Circling the button while the cats close in gets the mouse caught
  over and over; the mouse has to break off, lead the cats away and come
  back to the button ahead of them.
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
      templates: [cat]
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
    count: 3
    spawn: {away_from: [{object: mouse, distance: 10}, {object: button, distance: 6}]}
    character:
      speed: 2.2
      turn_rate: 180
      controller:
        program: (goto mouse)
      sensors:
        mouse: {nearest: mouse}
events:
  - on: use
    by: mouse
    near: {object: button, within: 1.0}
    cooldown: 20
    do:
      - reward: 1
  - on: contact
    between: [mouse, cat]
    cooldown: 60
    do:
      - reward: -5
      - respawn: a
reward_per_frame: 1
reference: >-
  (if (< (distance self cat) (* 2.5 2.5))
      (if (< (distance self button) (distance self cat))
          (if (< (distance self button) 2.5) use (goto button))
          (go (from cat)))
      (if (< (distance self button) 2.5) use (goto button)))
trivial: "(if (< (distance self button) 2.5) use (goto button))"
