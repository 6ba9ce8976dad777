# Issue 23, the control of burner_behind: the same heavy cover, but the burner
# stands aside, off the line from the arm's base, and only heats once the right
# button has been pressed.  The long push that takes the cover off lands it on the
# table, harmless; cook fails later for a reason of its own (the button).  Run
# again without the push, cook fails all the same, so the failure must not be
# blamed on the push: the later failure is incubated on its own (a press).
scenario burner_aside
use kitchen

robot panda at (0.0, 0.0)
table at (0.4625, 0.0) size (0.725, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)
location loc_d = (0.32, -0.12)
location loc_e = (0.32, -0.30)

entity cup    : container cylinder(r=0.035, h=0.08)  mass 1.0  friction 1.0  at loc_a  color blue
entity cover  : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup    color green
entity burner : heater    plate(0.12, 0.12)          static  at (0.45, -0.22)  color red
entity l_btn  : button    button(0.06)               static  at loc_d          color white
entity r_btn  : button    button(0.06)               static  at loc_e          color white

goal cooking(cup)

novelty heavy_and_button "a heavy cover, and a burner that needs the right button" {
  cover.mass = 3.0
  cover.friction = 0.7
  redefine powered(h: heater) := latched pressed(r_btn)
}
