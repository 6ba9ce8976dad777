# a scenario file given as PDDL
scenario heavy
use kitchen
goal not at(cover, loc_a)
