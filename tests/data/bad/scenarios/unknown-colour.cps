# a colour the catalog does not name, in a relation that compares colours
scenario toy
use kitchen
predicate painted(o: item) := colored(o, rd)
location loc_a = (0.5, 0.0)
entity box1 : item box(0.05, 0.05, 0.05) at loc_a
goal not at(box1, loc_a)
