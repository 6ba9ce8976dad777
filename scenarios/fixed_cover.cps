# Library, object property (control): the cover is now fixed where it lies, and repainted.
# Original: heavy_cover's world with a 0.5 kg cover; the default push takes it off the cup.
# Novelty: `static` and `color` changed by a novelty: the cover is glued to the cup (a body
# fixed in place, not a heavy one) and painted red. No push can move it.
scenario fixed_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty fixed "the cover is glued where it lies and painted red: nothing the arm does moves it" {
  cover.static = true
  cover.color = red
}
