name: ProtectTheChild
summary: Keep a wandering child fed while rivals race you for the food.
rules: |
  A child wanders slowly about a yard. Its health starts at 10 and drops by
  1 every two seconds; every frame you score the child's current health
  (0 to 10), so a well-kept child is worth up to 10 points a frame. Food
  appears at random places (one every 1.5 s, at most 6 at a time). Touching
  free food while holding nothing picks it up; touching the child while
  holding food feeds it: +3 health, at most 10. Two rivals run for the food
  too and eat whatever they reach. Early on every policy scores about the
  same, since the child starts healthy; the difference builds up through
  the minute and shows mostly at the end.
frames: 3600
seeds: 50
arena: {size: [20, 20]}
level:
  - boxes: {count: [2, 4], size: [[1, 2.5], [1, 2.5]], margin: 2.0}
vars: {health: 10}
objects:
  - name: guardian
    shape: cylinder
    radius: 0.45
    height: 1.0
    colour: "#2e86c1"
    character:
      speed: 3.5
      turn_rate: 270
      controller: policy
      sensors:
        food: {nearest: food, free: true}
        child: {nearest: child}
        rival: {nearest: rival}
        empty: {empty: true}
        health: {var: health}
  - name: child
    shape: cylinder
    radius: 0.35
    height: 0.7
    colour: "#f1948a"
    spawn: {away_from: {object: guardian, distance: 4}}
    character:
      speed: 1.2
      turn_rate: 180
      controller: {builtin: wander, turn_every: [60, 180], avoid: 1.5}
  - name: rival
    shape: cylinder
    radius: 0.45
    height: 1.0
    colour: "#7d3c98"
    count: 2
    spawn: {away_from: {object: guardian, distance: 5}}
    character:
      speed: 2.5
      turn_rate: 180
      controller: {program: "(goto food)"}
      sensors:
        food: {nearest: food, free: true}
  - name: food
    shape: cylinder
    radius: 0.3
    height: 0.3
    colour: "#27ae60"
    body: ghost
    rays: true
    count: 3
    pool: 6
events:
  - on: contact
    between: [guardian, food]
    if: [{holding: {who: a, what: nothing}}]
    do: [{pickup: {who: a, item: b}}]
  - on: contact
    between: [rival, food]
    do: [{despawn: b}]
  - on: contact
    between: [guardian, child]
    if: [{holding: {who: a, what: food}}]
    do: [{consume: a}, {add: {var: health, amount: 3, max: 10}}]
  - on: frame
    every: 120
    do: [{add: {var: health, amount: -1, min: 0}}]
  - on: frame
    every: 90
    do: [{spawn: food}]
  - on: frame
    do: [{reward: {var: health}}]
reward_per_frame: 10
reference: "(if empty (goto food) (goto child))"
trivial: "(goto child)"
