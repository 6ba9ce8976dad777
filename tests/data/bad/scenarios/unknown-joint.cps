# a joint no shape has
scenario toy
use kitchen
predicate stuck(b: button) := joint(b, plunge) >= 0.004
location loc_a = (0.5, 0.0)
entity box1 : item box(0.05, 0.05, 0.05) at loc_a
goal not at(box1, loc_a)
