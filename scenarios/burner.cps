# Experiment 3 of Gizzi et al.: cook, where the burner now needs a button.
# Novelty: a hidden rule of the world -- the burner only heats once the
# right button has been pressed.  The buttons are not in the failed plan,
# so only defocused incubation can find the press.
scenario burner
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

novelty needs_button "the burner only heats once the right button has been pressed" {
  redefine powered(h: heater) := latched pressed(r_btn)
}
