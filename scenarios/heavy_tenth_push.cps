# Two parameters at once, in physics (issue 11, the informed strategy's joint search): the
# library's short_push and heavy_cover's novelty together.
# The heavy cover of heavy_cover, and a push whose arm travels a tenth of what it is told (a
# controller novelty: the world executes movement_magnitude x 0.1).  Alone, no parameter helps:
# from the far side (orientation 180) the default travel (0.13 -> 0.013 m) only nudges the cover;
# from the near side no travel moves it.  Only a long push (0.3 -> 0.03 m) from the far side tips
# it off the cup, and a search along one parameter through the default never tries that pair.
scenario heavy_tenth_push
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty heavier_short "the heavy cover, and a push that travels a tenth as far as it is told" {
  cover.mass = 6.0
  cover.friction = 0.7
  controller push.movement_magnitude *= 0.1
}
