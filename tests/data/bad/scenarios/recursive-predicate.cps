# at uses far, far uses at
scenario toy
type item
predicate at(o: item, l: location) := near(o, l, 0.05) and far(o, l)
predicate far(o: item, l: location) := not at(o, l)
action push(o: item, from: location)
  controller push(target = o) {
    rate = 7 cm/s in [1, 150]
  }
  pre at(o, from)
  eff not at(o, from)
location loc_a = (0.5, 0.0)
entity box1 : item box(0.05, 0.05, 0.05) at loc_a
goal not at(box1, loc_a)
