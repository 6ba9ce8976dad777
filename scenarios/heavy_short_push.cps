# Library, two novelties at once: heavier cover and a push that falls short.
# Original: heavy_cover's 0.5 kg cover, pushed off the cup by the default push.
# Novelty: the cover is 6 kg (heavy_cover) and the arm executes half the commanded
# push travel; one variant must overcome both.
scenario heavy_short_push
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty heavier_and_short "a 6 kg cover, and a push that travels half of what it is told" {
  cover.mass = 6.0
  cover.friction = 0.7
  controller push.movement_magnitude *= 0.5
}
