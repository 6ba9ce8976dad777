# A window the Δn grid misses (issue 11).  The light cover of light_cover, and a push whose
# wrist is stuck at its default angle (a controller novelty: orientation is always 0 deg), so
# the fix the paper strategy finds there -- a push from the robot's side -- is gone.  What is
# left is the push's travel: too short and the cover stays on the cup, too long and it slides
# off the table.  In PyBullet the magnitudes that leave it on the table lie in narrow bands
# (`cpsdsl sweep scenarios/narrow_window.cps --action push --param movement_magnitude
# --points 30`), and none of them on the grid {0.01, 0.107, 0.203, 0.3} of Δn = 3.
# scenarios/narrow_window.rules.yaml states one such band for the symbolic backend.
scenario narrow_window
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)
location loc_c = (0.45, -0.20)

entity cup    : container cylinder(r=0.035, h=0.08)  mass 1.0  friction 1.0  at loc_a  color blue
entity cover  : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup    color green
entity burner : heater    plate(0.12, 0.12)          static  at loc_c  color red

goal cooking(cup)

novelty lighter_fixed_wrist "a light, slippery cover, and a push whose approach angle is stuck at 0 deg" {
  cover.mass = 0.02
  cover.friction = 0.05
  controller push.orientation = 0
}
