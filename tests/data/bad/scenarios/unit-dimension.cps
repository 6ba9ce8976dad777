# an angle for a speed
scenario toy
type item
predicate at(o: item, l: location) := near(o, l, 0.05)
action push(o: item, from: location)
  controller push(target = o) {
    rate = 7 deg in [1, 150]
  }
  pre at(o, from)
  eff not at(o, from)
location loc_a = (0.5, 0.0)
entity box1 : item box(0.05, 0.05, 0.05) at loc_a
goal not at(box1, loc_a)
