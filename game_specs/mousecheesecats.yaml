name: MouseCheeseCats
summary: A mouse collects cheese while cats guard their baskets and chase it when it comes close.
rules: |
  Three cheeses lie on the floor at any time; touching one eats it (1
  point) and a new one appears somewhere else, at least 6 m from the mouse.
  Three cats (orange) start each by its own basket (brown rings): a cat runs
  at the mouse whenever it is within 5 m, and otherwise walks back to the
  nearest basket. The cats are slower than the mouse (2.5 m/s against
  4 m/s) and turn more slowly. A cat touching the mouse catches it: the
  mouse loses 3 points and starts again at a random place at least 8 m from
  every cat (a second catch counts only a second later). The episode runs
  the whole minute; the score is cheese eaten minus 3 per catch, and can be
  negative. Round pillars stand on the floor. Cheese near a basket is
  guarded: running straight for every cheese gets the mouse caught again
  and again, and running from every cat that comes near leaves the cheese
  uneaten; the best policy weighs how close the cheese is against how close
  the cat is. `use` does nothing.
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
        cheese: {nearest: cheese}
      templates: [cat, cheese]
  - name: basket
    shape: cylinder
    radius: 0.7
    height: 0.1
    colour: "#b5651d"
    body: ghost
    count: 3
    spawn: {away_from: {object: basket, distance: 8}, clearance: 1.0}
  - name: cat
    shape: cylinder
    radius: 0.5
    height: 0.8
    colour: "#e07b28"
    count: 3
    spawn: {near: {object: basket, distance: 1.5}, away_from: {object: cat, distance: 6}}
    character:
      speed: 2.5
      turn_rate: 180
      controller:
        program: (if (< (distance self mouse) (x2 2.5)) (goto mouse) (goto basket))
      sensors:
        mouse: {nearest: mouse}
        basket: {nearest: basket}
  - name: cheese
    shape: cylinder
    radius: 0.3
    height: 0.3
    colour: "#f4d03f"
    body: ghost
    rays: true
    count: 3
    spawn: {away_from: {object: mouse, distance: 6}}
events:
  - on: contact
    between: [mouse, cheese]
    do:
      - reward: 1
      - respawn: b
  - on: contact
    between: [mouse, cat]
    cooldown: 60
    do:
      - reward: -3
      - respawn: a
reward_per_frame: 3
reference: >-
  (if (< (distance self cat) (x2 2.5))
      (if (< (x2 (distance self cheese)) (distance self cat))
          (go (to cheese))
          (if (< (gap (dir self)) 2.5)
              (go (maxDirection (* (gap #0) (rundist #0 cat))))
              (go (from cat))))
      (go (to cheese)))
trivial: "(goto cheese)"
