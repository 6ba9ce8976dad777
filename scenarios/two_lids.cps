# The light_cover/burner kitchen with two distractor lids: a mug with its own
# lid, and a small cap lying on the table.  Only the cover has rested on the
# cup, so only it is `lid_of(cover, cup)`: uncover_obj and cover_obj must use
# it (without lid_of the planner took the cap and the grasp of it missed).
# Novelty: the light, slippery cover of light_cover; nothing the plan needs
# is removed.
scenario two_lids
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)
location loc_c = (0.45, -0.20)

entity cup     : container cylinder(r=0.035, h=0.08)  mass 1.0  friction 1.0  at loc_a  color blue
entity cover   : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup    color green
entity burner  : heater    plate(0.12, 0.12)          static  at loc_c  color red
entity mug     : container cylinder(r=0.035, h=0.08)  mass 1.0   friction 1.0  at (0.42, 0.22)  color white
entity mug_lid : lid       box(0.08, 0.08, 0.015)     mass 0.2   friction 0.5  on mug           color yellow
entity cap     : lid       box(0.04, 0.04, 0.015)     mass 0.05  friction 0.5  at (0.56, 0.30)  color orange

goal cooking(cup)

novelty lighter "the cover is fifteen times lighter and slippery: a push sends it off the table" {
  cover.mass = 0.02
  cover.friction = 0.05
}
