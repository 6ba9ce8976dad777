# Library, an actuator change (a controller): the push falls short.
# Original: heavy_cover's 0.5 kg cover, pushed off the cup by the default push.
# Novelty: the arm executes a tenth of the commanded push travel (1.3 cm of 13):
# the cover tips back onto the cup (PHYSICS-NOTES: it needs about 4.5 cm to tip).
scenario short_push
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty short_stroke "the push travels a tenth of what it is told" {
  controller push.movement_magnitude *= 0.1
}
