# Two novelties in one world, the second hidden behind the first: the cover of
# light_cover (light and slippery: the default push throws it off the table,
# so cover_obj fails) and the burner rule of burner (it only heats once the
# right button has been pressed, so cook fails).  Cook's failure shows only
# once a push that keeps the cover on the table has fixed the first one: the
# agent must diagnose the new failure and start a second incubation for it,
# and the lesson `powered(?h)` belongs to cook, not to cover_obj.
scenario two_novelties
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)
location loc_c = (0.45, -0.20)
location loc_d = (0.32, -0.12)
location loc_e = (0.32, -0.30)

entity cup    : container cylinder(r=0.035, h=0.08)  mass 1.0  friction 1.0  at loc_a  color blue
entity cover  : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup    color green
entity burner : heater    plate(0.12, 0.12)          static  at loc_c  color red
entity l_btn  : button    button(0.06)               static  at loc_d  color white
entity r_btn  : button    button(0.06)               static  at loc_e  color white

goal cooking(cup)

novelty lighter_and_button "a light, slippery cover, and a burner that needs the right button" {
  cover.mass = 0.02
  cover.friction = 0.05
  redefine powered(h: heater) := latched pressed(r_btn)
}
